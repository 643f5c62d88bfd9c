//! Helpers of the report tests: PNG pixels, links of an HTML page.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("recon-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A decoded PNG, RGB.
pub struct Image {
    pub width: u32,
    pub height: u32,
    rgb: Vec<u8>,
}

impl Image {
    pub fn load(path: &Path) -> Image {
        let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        let channels = info.color_type.samples();
        assert!(channels >= 3, "{}: {:?}", path.display(), info.color_type);
        let mut rgb = Vec::with_capacity((info.width * info.height * 3) as usize);
        for y in 0..info.height as usize {
            let line = &buf[y * info.line_size..];
            for x in 0..info.width as usize {
                rgb.extend_from_slice(&line[x * channels..x * channels + 3]);
            }
        }
        Image {
            width: info.width,
            height: info.height,
            rgb,
        }
    }

    pub fn pixel(&self, x: i32, y: i32) -> (u8, u8, u8) {
        let k = (y as usize * self.width as usize + x as usize) * 3;
        (self.rgb[k], self.rgb[k + 1], self.rgb[k + 2])
    }

    /// Pixels that are not white.
    pub fn non_white(&self) -> usize {
        self.rgb.chunks(3).filter(|p| p != &[255, 255, 255]).count()
    }

    /// Pixels within `tol` of this colour in every channel.
    pub fn count_near(&self, rgb: (u8, u8, u8), tol: u8) -> usize {
        self.rgb
            .chunks(3)
            .filter(|p| {
                p[0].abs_diff(rgb.0) <= tol
                    && p[1].abs_diff(rgb.1) <= tol
                    && p[2].abs_diff(rgb.2) <= tol
            })
            .count()
    }

    /// Pixels of exactly this colour.
    pub fn count(&self, rgb: (u8, u8, u8)) -> usize {
        self.rgb
            .chunks(3)
            .filter(|p| (p[0], p[1], p[2]) == rgb)
            .count()
    }
}

pub fn rgb(c: plotters::style::RGBColor) -> (u8, u8, u8) {
    (c.0, c.1, c.2)
}

/// The values of `src="…"` and `href="…"` attributes (anchors excluded).
pub fn links(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["src=\"", "href=\""] {
        for part in html.split(attr).skip(1) {
            if let Some(end) = part.find('"') {
                let link = &part[..end];
                if !link.starts_with('#') {
                    out.push(link.replace("&amp;", "&"));
                }
            }
        }
    }
    out
}
