//! The HTML report (seed 001 step 15, "prepare a final report"): one
//! self-contained page (styles inline, figures as files next to it, linked
//! by relative paths) organised along seed 001's steps. Every piece of text
//! that comes from a user's file or a run goes through [`escape`].

use std::fmt::Write as _;
use std::path::Path;

/// Escapes text for HTML (element content and quoted attribute values).
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// A number for a table: `digits` decimals, "—" for NaN or infinite.
pub fn num(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "—".into()
    }
}

/// The page being written: sections of HTML built with the helpers below.
#[derive(Debug, Default)]
pub struct Page {
    body: String,
    toc: Vec<(String, String)>,
}

impl Page {
    /// Opens a section (an `<h2>` with an anchor, listed in the contents).
    pub fn section(&mut self, anchor: &str, title: &str) {
        self.toc.push((anchor.to_string(), title.to_string()));
        let _ = writeln!(
            self.body,
            "<h2 id=\"{}\">{}</h2>",
            escape(anchor),
            escape(title)
        );
    }

    pub fn heading(&mut self, title: &str) {
        let _ = writeln!(self.body, "<h3>{}</h3>", escape(title));
    }

    /// A paragraph of plain text.
    pub fn para(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p>{}</p>", escape(text));
    }

    /// A note saying what is missing and what to run to get it.
    pub fn missing(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p class=\"missing\">{}</p>", escape(text));
    }

    /// A preformatted block (e.g. the case file).
    pub fn pre(&mut self, text: &str) {
        let _ = writeln!(self.body, "<pre>{}</pre>", escape(text));
    }

    /// A bulleted list.
    pub fn list<S: AsRef<str>>(&mut self, items: &[S]) {
        self.body.push_str("<ul>\n");
        for i in items {
            let _ = writeln!(self.body, "<li>{}</li>", escape(i.as_ref()));
        }
        self.body.push_str("</ul>\n");
    }

    /// A table: a header row and rows of cells (all text escaped).
    pub fn table<S: AsRef<str>>(&mut self, head: &[&str], rows: &[Vec<S>]) {
        self.body.push_str("<table>\n<tr>");
        for h in head {
            let _ = write!(self.body, "<th>{}</th>", escape(h));
        }
        self.body.push_str("</tr>\n");
        for r in rows {
            self.body.push_str("<tr>");
            for c in r {
                let _ = write!(self.body, "<td>{}</td>", escape(c.as_ref()));
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</table>\n");
    }

    /// A figure file (relative to the page), with its caption; the SVG next
    /// to a PNG is linked.
    pub fn figure(&mut self, src: &str, caption: &str) {
        let svg = src.strip_suffix(".png").map(|s| format!("{s}.svg"));
        let _ = write!(
            self.body,
            "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1}",
            escape(src),
            escape(caption)
        );
        if let Some(svg) = svg {
            let _ = write!(self.body, " (<a href=\"{}\">SVG</a>)", escape(&svg));
        }
        self.body.push_str("</figcaption></figure>\n");
    }

    /// Appends another page's body and contents.
    pub fn append(&mut self, other: Page) {
        self.body.push_str(&other.body);
        self.toc.extend(other.toc);
    }

    /// Writes the page to `path`.
    pub fn write(&self, path: &Path, title: &str) -> std::io::Result<()> {
        let mut html = String::new();
        let _ = writeln!(
            html,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>",
            escape(title),
            escape(title)
        );
        html.push_str("<nav><ol>\n");
        for (a, t) in &self.toc {
            let _ = writeln!(
                html,
                "<li><a href=\"#{}\">{}</a></li>",
                escape(a),
                escape(t)
            );
        }
        html.push_str("</ol></nav>\n");
        html.push_str(&self.body);
        html.push_str("</body>\n</html>\n");
        std::fs::write(path, html)
    }
}

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}\
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;margin-top:2em}\
table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}\
th{background:#f0f0f0}figure{margin:1em 0}img{max-width:100%;border:1px solid #ddd}\
figcaption{font-size:0.9em;color:#555}pre{background:#f7f7f7;padding:0.8em;overflow-x:auto;font-size:0.85em}\
.missing{color:#8a4b00;background:#fff6e5;padding:0.5em}nav ol{columns:2}";
