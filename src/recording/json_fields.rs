//! The mapped fields of a JSON message (MCAP `json` encoding, seed 001's
//! recorded time histories arriving as one small JSON object per message).
//!
//! Two readers give the same [`JsonMessage`]:
//! - [`JsonWant::read`] walks the message once with serde, keeps only the
//!   wanted keys (a tree built from the map's field paths) and skips every
//!   other value without building it: no DOM, no allocation for the keys;
//! - [`JsonMessage::from_dom`] looks the paths up in a parsed
//!   `serde_json::Value` (array indices such as `a[2]` allowed).
//!
//! The fast reader declines (returns `None`) whenever its answer could differ
//! from the DOM's: invalid JSON, a wanted object that is not an object, a
//! duplicated wanted key, a value that is not a number, string or null, a
//! stamp it cannot read. The caller then uses the DOM, so results and
//! warnings are the same whichever reader ran (tested below).

use serde::de::{self, DeserializeSeed, IgnoredAny, MapAccess, Visitor};
use std::borrow::Cow;
use std::fmt;

/// A mapped field's value in one message.
#[derive(Debug, Clone, PartialEq)]
pub enum JsonField<'d> {
    Null,
    Number(f64),
    Text(Cow<'d, str>),
    /// Anything else (bool, object, array), as JSON text for the warning.
    Other(String),
}

impl JsonField<'_> {
    /// The value as JSON text (how a warning quotes it).
    pub fn to_json(&self) -> String {
        match self {
            JsonField::Null => "null".into(),
            JsonField::Number(x) => serde_json::Value::from(*x).to_string(),
            JsonField::Text(t) => serde_json::Value::from(t.as_ref()).to_string(),
            JsonField::Other(s) => s.clone(),
        }
    }
}

/// The wanted fields of one message: per path (in the decoder's order) its
/// value or `None` when absent, and the stamp in seconds when one was wanted
/// and found.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonMessage<'d> {
    pub stamp_s: Option<f64>,
    pub fields: Vec<Option<JsonField<'d>>>,
}

/// Follows `path` ("a.b[2]" segments, already split at dots) in a DOM.
pub fn json_get<'v>(v: &'v serde_json::Value, path: &[String]) -> Option<&'v serde_json::Value> {
    let mut cur = v;
    for seg in path {
        // "name[2][0]"
        let (name, rest) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg.as_str(), ""),
        };
        cur = cur.get(name)?;
        let mut rest = rest;
        while let Some(close) = rest.find(']') {
            let idx: usize = rest.get(1..close)?.parse().ok()?;
            cur = cur.get(idx)?;
            rest = &rest[close + 1..];
        }
    }
    Some(cur)
}

/// A stamp: seconds, or `{sec|secs, nanosec|nsec}` (ROS 1 and 2 names).
pub fn json_stamp(v: &serde_json::Value) -> Option<f64> {
    if let Some(x) = v.as_f64() {
        return Some(x);
    }
    let sec = v.get("sec").or_else(|| v.get("secs"))?.as_f64()?;
    let ns = v
        .get("nanosec")
        .or_else(|| v.get("nsec"))
        .and_then(|n| n.as_f64())
        .unwrap_or(0.0);
    Some(sec + ns * 1e-9)
}

impl<'d> JsonMessage<'d> {
    /// The wanted fields looked up in a parsed message.
    pub fn from_dom(
        v: &'d serde_json::Value,
        paths: &[(usize, Vec<String>)],
        stamp: Option<&[String]>,
    ) -> JsonMessage<'d> {
        let fields = paths
            .iter()
            .map(|(_, p)| {
                json_get(v, p).map(|x| match x {
                    serde_json::Value::Null => JsonField::Null,
                    serde_json::Value::Number(n) => n
                        .as_f64()
                        .map_or(JsonField::Other(x.to_string()), JsonField::Number),
                    serde_json::Value::String(s) => JsonField::Text(Cow::Borrowed(s)),
                    other => JsonField::Other(other.to_string()),
                })
            })
            .collect();
        JsonMessage {
            stamp_s: stamp.and_then(|sp| json_get(v, sp)).and_then(json_stamp),
            fields,
        }
    }
}

/// The tree of wanted keys of a topic's messages.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonWant {
    keys: Vec<(String, WantNode)>,
}

#[derive(Debug, Clone, PartialEq)]
enum WantNode {
    /// The value of these paths (indices into the decoder's paths).
    Field(Vec<usize>),
    Stamp,
    Object(JsonWant),
}

/// At most this many wanted keys in one object (a bit mask finds duplicates).
const MAX_KEYS_PER_OBJECT: usize = 64;

impl JsonWant {
    /// The tree for these paths and stamp path, or `None` when the fast
    /// reader cannot serve them (an array index, a path that is a prefix of
    /// another, too many keys in one object).
    pub fn build(paths: &[(usize, Vec<String>)], stamp: Option<&[String]>) -> Option<JsonWant> {
        let mut root = JsonWant { keys: Vec::new() };
        for (j, (_, p)) in paths.iter().enumerate() {
            root.insert(p, WantNode::Field(vec![j]))?;
        }
        if let Some(sp) = stamp {
            root.insert(sp, WantNode::Stamp)?;
        }
        root.fits().then_some(root)
    }

    fn fits(&self) -> bool {
        self.keys.len() <= MAX_KEYS_PER_OBJECT
            && self.keys.iter().all(|(_, n)| match n {
                WantNode::Object(o) => o.fits(),
                _ => true,
            })
    }

    fn insert(&mut self, path: &[String], leaf: WantNode) -> Option<()> {
        let (first, rest) = path.split_first()?;
        if first.contains('[') || first.contains(']') {
            return None;
        }
        let Some(at) = self.keys.iter().position(|(k, _)| k == first) else {
            let node = if rest.is_empty() {
                leaf
            } else {
                let mut sub = JsonWant { keys: Vec::new() };
                sub.insert(rest, leaf)?;
                WantNode::Object(sub)
            };
            self.keys.push((first.clone(), node));
            return Some(());
        };
        match (&mut self.keys[at].1, rest.is_empty(), leaf) {
            (WantNode::Object(o), false, leaf) => o.insert(rest, leaf),
            (WantNode::Field(js), true, WantNode::Field(more)) => {
                js.extend(more);
                Some(())
            }
            _ => None,
        }
    }

    /// Reads the wanted fields of one message in one pass, or `None` when
    /// the DOM must decide (see the module doc).
    pub fn read<'d>(&self, data: &'d [u8], paths: usize) -> Option<JsonMessage<'d>> {
        let mut out = JsonMessage {
            stamp_s: None,
            fields: vec![None; paths],
        };
        let mut stamp_found = !self.wants_stamp();
        let mut de = serde_json::Deserializer::from_slice(data);
        ObjectSeed {
            want: self,
            out: &mut out,
            stamp_found: &mut stamp_found,
        }
        .deserialize(&mut de)
        .ok()?;
        de.end().ok()?;
        stamp_found.then_some(out)
    }

    fn wants_stamp(&self) -> bool {
        self.keys.iter().any(|(_, n)| match n {
            WantNode::Stamp => true,
            WantNode::Object(o) => o.wants_stamp(),
            WantNode::Field(_) => false,
        })
    }
}

struct ObjectSeed<'w, 'o, 'd> {
    want: &'w JsonWant,
    out: &'o mut JsonMessage<'d>,
    stamp_found: &'o mut bool,
}

impl<'de> DeserializeSeed<'de> for ObjectSeed<'_, '_, 'de> {
    type Value = ();
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for ObjectSeed<'_, '_, 'de> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an object")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = 0u64;
        while let Some(key) = map.next_key_seed(KeySeed(self.want))? {
            let Some(i) = key else {
                map.next_value::<IgnoredAny>()?;
                continue;
            };
            if seen & (1 << i) != 0 {
                return Err(de::Error::custom("duplicated key"));
            }
            seen |= 1 << i;
            match &self.want.keys[i].1 {
                WantNode::Field(js) => {
                    let v = map.next_value_seed(FieldSeed)?;
                    for &j in js {
                        if let Some(slot) = self.out.fields.get_mut(j) {
                            *slot = Some(v.clone());
                        }
                    }
                }
                WantNode::Stamp => {
                    self.out.stamp_s = Some(map.next_value_seed(StampSeed)?);
                    *self.stamp_found = true;
                }
                WantNode::Object(o) => map.next_value_seed(ObjectSeed {
                    want: o,
                    out: &mut *self.out,
                    stamp_found: &mut *self.stamp_found,
                })?,
            }
        }
        Ok(())
    }
}

/// A key: its index among the wanted keys, `None` when not wanted.
struct KeySeed<'w>(&'w JsonWant);

impl<'de> DeserializeSeed<'de> for KeySeed<'_> {
    type Value = Option<usize>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Option<usize>, D::Error> {
        d.deserialize_str(self)
    }
}

impl<'de> Visitor<'de> for KeySeed<'_> {
    type Value = Option<usize>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a key")
    }
    fn visit_str<E: de::Error>(self, k: &str) -> Result<Option<usize>, E> {
        Ok(self.0.keys.iter().position(|(w, _)| w == k))
    }
}

/// A wanted value: a number, a string or null (anything else declines).
struct FieldSeed;

impl<'de> DeserializeSeed<'de> for FieldSeed {
    type Value = JsonField<'de>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<JsonField<'de>, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for FieldSeed {
    type Value = JsonField<'de>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number, a string or null")
    }
    fn visit_unit<E: de::Error>(self) -> Result<JsonField<'de>, E> {
        Ok(JsonField::Null)
    }
    fn visit_f64<E: de::Error>(self, x: f64) -> Result<JsonField<'de>, E> {
        Ok(JsonField::Number(x))
    }
    fn visit_u64<E: de::Error>(self, x: u64) -> Result<JsonField<'de>, E> {
        Ok(JsonField::Number(x as f64))
    }
    fn visit_i64<E: de::Error>(self, x: i64) -> Result<JsonField<'de>, E> {
        Ok(JsonField::Number(x as f64))
    }
    fn visit_borrowed_str<E: de::Error>(self, s: &'de str) -> Result<JsonField<'de>, E> {
        Ok(JsonField::Text(Cow::Borrowed(s)))
    }
    fn visit_str<E: de::Error>(self, s: &str) -> Result<JsonField<'de>, E> {
        Ok(JsonField::Text(Cow::Owned(s.to_string())))
    }
}

/// A stamp (see [`json_stamp`]); declines on anything the DOM reader would
/// read differently (a part that is not a number, a duplicated part).
struct StampSeed;

impl<'de> DeserializeSeed<'de> for StampSeed {
    type Value = f64;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<f64, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for StampSeed {
    type Value = f64;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("seconds or {sec, nanosec}")
    }
    fn visit_f64<E: de::Error>(self, x: f64) -> Result<f64, E> {
        Ok(x)
    }
    fn visit_u64<E: de::Error>(self, x: u64) -> Result<f64, E> {
        Ok(x as f64)
    }
    fn visit_i64<E: de::Error>(self, x: i64) -> Result<f64, E> {
        Ok(x as f64)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<f64, A::Error> {
        const PARTS: [&str; 4] = ["sec", "secs", "nanosec", "nsec"];
        let mut parts: [Option<f64>; 4] = [None; 4];
        while let Some(key) = map.next_key::<Cow<'de, str>>()? {
            match PARTS.iter().position(|p| *p == key) {
                Some(i) if parts[i].is_some() => {
                    return Err(de::Error::custom("duplicated stamp part"));
                }
                Some(i) => match map.next_value_seed(FieldSeed)? {
                    JsonField::Number(x) => parts[i] = Some(x),
                    _ => return Err(de::Error::custom("stamp part is not a number")),
                },
                None => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        let sec = parts[0]
            .or(parts[1])
            .ok_or_else(|| de::Error::custom("no sec"))?;
        Ok(sec + parts[2].or(parts[3]).unwrap_or(0.0) * 1e-9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paths(fields: &[&str]) -> Vec<(usize, Vec<String>)> {
        fields
            .iter()
            .enumerate()
            .map(|(k, f)| (k, f.split('.').map(str::to_string).collect()))
            .collect()
    }

    fn both<'d>(
        data: &'d str,
        paths: &[(usize, Vec<String>)],
        stamp: Option<&[String]>,
        dom: &'d mut Option<serde_json::Value>,
    ) -> (Option<JsonMessage<'d>>, Option<JsonMessage<'d>>) {
        let want = JsonWant::build(paths, stamp).expect("plain paths build");
        let fast = want.read(data.as_bytes(), paths.len());
        *dom = serde_json::from_str(data).ok();
        let slow = dom.as_ref().map(|v| JsonMessage::from_dom(v, paths, stamp));
        (fast, slow)
    }

    #[test]
    fn fast_reader_agrees_with_the_dom_or_declines() {
        let p = paths(&["pose.alt", "pose.ias", "mode", "pose.alt"]);
        let stamp: Vec<String> = vec!["header".into(), "stamp".into()];
        let messages = [
            // (message, whether the fast reader must answer)
            (
                r#"{"header":{"stamp":{"sec":12,"nanosec":500000000}},"pose":{"alt":1523.25,"ias":-3,"x":[1,{"y":2}]},"mode":"FLAPS 15"}"#,
                true,
            ),
            (
                r#"{"pose":{"ias":7e2,"alt":null},"header":{"stamp":3.5},"extra":{"pose":{"alt":9}}}"#,
                true,
            ),
            (
                r#"{"header":{"stamp":{"secs":4,"nsec":25}},"pose":{},"mode":"tab\tand \"quote\"","p\u006fse":1}"#,
                false,
            ), // escaped duplicate key 'pose' → DOM
            (
                r#"{"header":{"stamp":{"secs":4}},"pose":{"alt":1,"alt":2}}"#,
                false,
            ), // duplicated wanted key
            (
                r#"{"header":{"stamp":{"sec":"x"}},"pose":{"alt":1}}"#,
                false,
            ), // stamp not readable
            (r#"{"pose":{"alt":1}}"#, false), // no stamp
            (r#"{"header":{"stamp":1},"pose":{"alt":true}}"#, false), // bool
            (r#"{"header":{"stamp":1},"pose":7}"#, false), // not an object
            (r#"{"header":{"stamp":1},"pose":{"alt":1}"#, false), // truncated
            (
                r#"{"header":{"stamp":1},"pose":{"alt":18446744073709551616}}"#,
                true,
            ), // beyond u64
        ];
        for (text, answers) in messages {
            let mut dom = None;
            let (fast, slow) = both(text, &p, Some(&stamp), &mut dom);
            assert_eq!(fast.is_some(), answers, "{text}");
            if let Some(f) = fast {
                assert_eq!(Some(f), slow, "{text}");
            }
        }
        // the first message, field by field
        let mut dom = None;
        let (fast, _) = both(messages[0].0, &p, Some(&stamp), &mut dom);
        let m = fast.expect("answers");
        assert_eq!(m.stamp_s, Some(12.5));
        assert_eq!(m.fields[0], Some(JsonField::Number(1523.25)));
        assert_eq!(m.fields[1], Some(JsonField::Number(-3.0)));
        assert_eq!(m.fields[2], Some(JsonField::Text("FLAPS 15".into())));
        assert_eq!(m.fields[3], m.fields[0]);
    }

    #[test]
    fn paths_the_fast_reader_cannot_serve() {
        assert!(JsonWant::build(&paths(&["a[2]"]), None).is_none());
        assert!(JsonWant::build(&paths(&["a", "a.b"]), None).is_none());
        assert!(JsonWant::build(&paths(&["a.b", "a"]), None).is_none());
        let stamp: Vec<String> = vec!["t".into()];
        assert!(JsonWant::build(&paths(&["t"]), Some(&stamp)).is_none());
        let many: Vec<String> = (0..65).map(|i| format!("k{i}")).collect();
        let refs: Vec<&str> = many.iter().map(String::as_str).collect();
        assert!(JsonWant::build(&paths(&refs), None).is_none());
        assert!(JsonWant::build(&paths(&refs[..64]), None).is_some());
    }
}
