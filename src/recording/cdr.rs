//! OMG CDR (XCDR1, what ROS 2 writes) decoding driven by a parsed
//! [`super::ros2msg::MsgSchema`].
//!
//! A message is a 4-byte encapsulation header (`00 01` little-endian, `00 00`
//! big-endian), then the fields in order, each primitive aligned to its size
//! (at most 8) counted from the end of the header; strings are a `u32` length
//! including the terminating NUL, sequences a `u32` count, fixed arrays have
//! no count. Every read is bounds-checked: a short or corrupt message is an
//! error with the byte offset inside the message, never a panic, and a
//! sequence count larger than the bytes left is refused before allocating.

use super::ros2msg::{ArrayKind, FieldType, MsgSchema, Prim, Step};

/// A decoded value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    UInt(u64),
    Float(f64),
    Str(String),
    Array(Vec<Value>),
    /// Field values in definition order.
    Struct(Vec<Value>),
}

impl Value {
    /// The value as a number, if it is one.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
            Value::Int(i) => Some(*i as f64),
            Value::UInt(u) => Some(*u as f64),
            Value::Float(f) => Some(*f),
            _ => None,
        }
    }

    /// Follows a compiled path.
    pub fn get(&self, steps: &[Step]) -> Option<&Value> {
        let mut v = self;
        for s in steps {
            v = match (s, v) {
                (Step::Field(i), Value::Struct(fs)) => fs.get(*i)?,
                (Step::Index(i), Value::Array(xs)) => xs.get(*i)?,
                _ => return None,
            };
        }
        Some(v)
    }
}

/// A decoding error at a byte offset of the message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("CDR byte {offset}: {message}")]
pub struct CdrError {
    pub offset: usize,
    pub message: String,
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    origin: usize,
    little: bool,
}

impl<'a> Reader<'a> {
    fn err(&self, message: impl Into<String>) -> CdrError {
        CdrError {
            offset: self.pos,
            message: message.into(),
        }
    }

    fn align(&mut self, n: usize) {
        let rel = self.pos - self.origin;
        let pad = (n - rel % n) % n;
        self.pos += pad;
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], CdrError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(e) => {
                let s = &self.buf[self.pos..e];
                self.pos = e;
                Ok(s)
            }
            None => Err(self.err(format!(
                "expected {n} bytes of {what}, found {}",
                self.buf.len().saturating_sub(self.pos)
            ))),
        }
    }

    fn fixed<const N: usize>(&mut self, what: &str) -> Result<[u8; N], CdrError> {
        if N > 1 {
            self.align(N.min(8));
        }
        let s = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        if !self.little {
            a.reverse();
        }
        Ok(a)
    }

    fn u32(&mut self, what: &str) -> Result<u32, CdrError> {
        Ok(u32::from_le_bytes(self.fixed::<4>(what)?))
    }

    fn prim(&mut self, p: Prim) -> Result<Value, CdrError> {
        Ok(match p {
            Prim::Bool => Value::Bool(self.fixed::<1>("bool")?[0] != 0),
            Prim::Byte | Prim::U8 | Prim::Char => {
                Value::UInt(u64::from(self.fixed::<1>("uint8")?[0]))
            }
            Prim::I8 => Value::Int(i64::from(i8::from_le_bytes(self.fixed::<1>("int8")?))),
            Prim::I16 => Value::Int(i64::from(i16::from_le_bytes(self.fixed::<2>("int16")?))),
            Prim::U16 => Value::UInt(u64::from(u16::from_le_bytes(self.fixed::<2>("uint16")?))),
            Prim::I32 => Value::Int(i64::from(i32::from_le_bytes(self.fixed::<4>("int32")?))),
            Prim::U32 => Value::UInt(u64::from(u32::from_le_bytes(self.fixed::<4>("uint32")?))),
            Prim::I64 => Value::Int(i64::from_le_bytes(self.fixed::<8>("int64")?)),
            Prim::U64 => Value::UInt(u64::from_le_bytes(self.fixed::<8>("uint64")?)),
            Prim::F32 => Value::Float(f64::from(f32::from_le_bytes(self.fixed::<4>("float32")?))),
            Prim::F64 => Value::Float(f64::from_le_bytes(self.fixed::<8>("float64")?)),
            Prim::String => {
                let n = self.u32("string length")? as usize;
                let bytes = self.take(n, "string")?;
                let bytes = bytes.strip_suffix(&[0]).unwrap_or(bytes);
                Value::Str(String::from_utf8_lossy(bytes).into_owned())
            }
            Prim::WString => {
                // Fast-CDR: u32 count of 4-byte characters (no terminator counted)
                let n = self.u32("wstring length")? as usize;
                let bytes = self.take(n.saturating_mul(4), "wstring")?;
                let s: String = bytes
                    .chunks_exact(4)
                    .filter_map(|c| {
                        let mut a = [0u8; 4];
                        a.copy_from_slice(c);
                        let code = if self.little {
                            u32::from_le_bytes(a)
                        } else {
                            u32::from_be_bytes(a)
                        };
                        char::from_u32(code)
                    })
                    .collect();
                Value::Str(s)
            }
        })
    }

    fn one(&mut self, schema: &MsgSchema, ty: &FieldType, depth: usize) -> Result<Value, CdrError> {
        match ty {
            FieldType::Prim(p) => self.prim(*p),
            FieldType::Msg(name) => {
                if depth > 64 {
                    return Err(self.err("types nested deeper than 64"));
                }
                let def = schema
                    .def(name)
                    .ok_or_else(|| self.err(format!("type '{name}' not in the schema")))?;
                let mut fields = Vec::with_capacity(def.fields.len());
                for f in &def.fields {
                    let v = match f.array {
                        ArrayKind::Single => self.one(schema, &f.ty, depth + 1)?,
                        ArrayKind::Fixed(n) => self.many(schema, &f.ty, n, depth)?,
                        ArrayKind::Bounded(max) => {
                            let n = self.u32("sequence length")? as usize;
                            if n > max {
                                return Err(self.err(format!(
                                    "sequence '{}' has {n} elements, more than its bound {max}",
                                    f.name
                                )));
                            }
                            self.many(schema, &f.ty, n, depth)?
                        }
                        ArrayKind::Unbounded => {
                            let n = self.u32("sequence length")? as usize;
                            self.many(schema, &f.ty, n, depth)?
                        }
                    };
                    fields.push(v);
                }
                Ok(Value::Struct(fields))
            }
        }
    }

    fn many(
        &mut self,
        schema: &MsgSchema,
        ty: &FieldType,
        n: usize,
        depth: usize,
    ) -> Result<Value, CdrError> {
        // every element takes at least one byte: refuse counts past the end
        let left = self.buf.len().saturating_sub(self.pos);
        if n > left {
            return Err(self.err(format!(
                "array of {n} elements, but only {left} bytes are left"
            )));
        }
        let mut xs = Vec::with_capacity(n);
        for _ in 0..n {
            xs.push(self.one(schema, ty, depth + 1)?);
        }
        Ok(Value::Array(xs))
    }
}

/// Decodes one CDR message of the schema's root type.
pub fn decode(schema: &MsgSchema, data: &[u8]) -> Result<Value, CdrError> {
    if data.len() < 4 {
        return Err(CdrError {
            offset: 0,
            message: format!(
                "expected a 4-byte encapsulation header, found {} bytes",
                data.len()
            ),
        });
    }
    let little = match (data[0], data[1]) {
        (0, 1) => true,
        (0, 0) => false,
        (a, b) => {
            return Err(CdrError {
                offset: 0,
                message: format!(
                    "encapsulation {a:02x} {b:02x} is not plain CDR (expected 00 01 little-endian or 00 00 big-endian)"
                ),
            });
        }
    };
    let mut r = Reader {
        buf: data,
        pos: 4,
        origin: 4,
        little,
    };
    r.one(schema, &FieldType::Msg(schema.root.clone()), 0)
}

/// Encodes a value of the schema's root type (little-endian); used by tests
/// and the fuzz corpus to make messages of any schema.
pub fn encode(schema: &MsgSchema, value: &Value, little: bool) -> Option<Vec<u8>> {
    struct W {
        buf: Vec<u8>,
        little: bool,
    }
    impl W {
        fn align(&mut self, n: usize) {
            let rel = self.buf.len() - 4;
            let pad = (n - rel % n) % n;
            self.buf.extend(std::iter::repeat_n(0u8, pad));
        }
        fn put(&mut self, mut b: Vec<u8>) {
            if b.len() > 1 {
                self.align(b.len().min(8));
            }
            if !self.little {
                b.reverse();
            }
            self.buf.extend(b);
        }
    }
    fn prim(w: &mut W, p: Prim, v: &Value) -> Option<()> {
        let f = v.as_f64();
        match p {
            Prim::Bool | Prim::Byte | Prim::U8 | Prim::Char | Prim::I8 => {
                w.put(vec![f? as i64 as u8])
            }
            Prim::I16 => w.put((f? as i16).to_le_bytes().to_vec()),
            Prim::U16 => w.put((f? as u16).to_le_bytes().to_vec()),
            Prim::I32 => w.put((f? as i32).to_le_bytes().to_vec()),
            Prim::U32 => w.put((f? as u32).to_le_bytes().to_vec()),
            Prim::I64 => w.put((f? as i64).to_le_bytes().to_vec()),
            Prim::U64 => w.put((f? as u64).to_le_bytes().to_vec()),
            Prim::F32 => w.put((f? as f32).to_le_bytes().to_vec()),
            Prim::F64 => w.put(f?.to_le_bytes().to_vec()),
            Prim::String | Prim::WString => {
                let Value::Str(s) = v else { return None };
                w.put(((s.len() + 1) as u32).to_le_bytes().to_vec());
                w.buf.extend(s.as_bytes());
                w.buf.push(0);
            }
        }
        Some(())
    }
    fn one(w: &mut W, s: &MsgSchema, ty: &FieldType, v: &Value) -> Option<()> {
        match ty {
            FieldType::Prim(p) => prim(w, *p, v),
            FieldType::Msg(name) => {
                let def = s.def(name)?;
                let Value::Struct(fs) = v else { return None };
                for (f, fv) in def.fields.iter().zip(fs) {
                    match f.array {
                        ArrayKind::Single => one(w, s, &f.ty, fv)?,
                        _ => {
                            let Value::Array(xs) = fv else { return None };
                            if f.array != ArrayKind::Fixed(xs.len()) {
                                w.put((xs.len() as u32).to_le_bytes().to_vec());
                            }
                            for x in xs {
                                one(w, s, &f.ty, x)?;
                            }
                        }
                    }
                }
                Some(())
            }
        }
    }
    let mut w = W {
        buf: vec![0, if little { 1 } else { 0 }, 0, 0],
        little,
    };
    one(&mut w, schema, &FieldType::Msg(schema.root.clone()), value)?;
    Some(w.buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schema() -> MsgSchema {
        MsgSchema::parse(
            "t/msg/M",
            "builtin_interfaces/Time stamp\nuint8 flag\nfloat64 x\nstring name\nint16[] seq\nInner[2] pair\n====\nMSG: t/Inner\nfloat32 a\nstring b\n",
        )
        .unwrap()
    }

    #[test]
    fn hand_made_little_endian_message_decodes() {
        // header; stamp sec=5 nanosec=250000000; flag=1; pad to 8; x=2.5; name "ab"
        let mut m = vec![0u8, 1, 0, 0];
        m.extend(5i32.to_le_bytes());
        m.extend(250_000_000u32.to_le_bytes());
        m.push(1); // flag at rel 8
        m.extend([0u8; 7]); // align 8 -> rel 16
        m.extend(2.5f64.to_le_bytes());
        m.extend(3u32.to_le_bytes());
        m.extend(b"ab\0");
        m.push(0); // align 4 for the sequence count -> rel 32
        m.extend(2u32.to_le_bytes());
        m.extend((-3i16).to_le_bytes());
        m.extend(7i16.to_le_bytes());
        for (a, b) in [(1.5f32, "p"), (-2.0f32, "q")] {
            while (m.len() - 4) % 4 != 0 {
                m.push(0);
            }
            m.extend(a.to_le_bytes());
            m.extend(2u32.to_le_bytes());
            m.extend(b.as_bytes());
            m.push(0);
        }
        let s = schema();
        let v = decode(&s, &m).unwrap();
        assert_eq!(
            v.get(&s.compile_path("stamp.sec").unwrap()),
            Some(&Value::Int(5))
        );
        assert_eq!(
            v.get(&s.compile_path("x").unwrap()),
            Some(&Value::Float(2.5))
        );
        assert_eq!(
            v.get(&s.compile_path("name").unwrap()),
            Some(&Value::Str("ab".into()))
        );
        assert_eq!(
            v.get(&s.compile_path("seq[0]").unwrap()),
            Some(&Value::Int(-3))
        );
        assert_eq!(
            v.get(&s.compile_path("pair[1].a").unwrap()),
            Some(&Value::Float(-2.0))
        );
        assert_eq!(
            v.get(&s.compile_path("pair[1].b").unwrap()),
            Some(&Value::Str("q".into()))
        );
        // our encoder writes the same bytes, and big-endian decodes the same values
        assert_eq!(encode(&s, &v, true).unwrap(), m);
        let be = encode(&s, &v, false).unwrap();
        assert_eq!(be[1], 0);
        assert_eq!(decode(&s, &be).unwrap(), v);
        // every truncation is an error, never a panic
        for n in 0..m.len() {
            assert!(decode(&s, &m[..n]).is_err(), "{n}");
        }
    }

    #[test]
    fn huge_counts_are_refused() {
        let s = schema();
        let mut m = vec![0u8, 1, 0, 0];
        m.extend([0u8; 8]);
        m.push(0);
        m.extend([0u8; 7]);
        m.extend(0f64.to_le_bytes());
        m.extend(1u32.to_le_bytes());
        m.push(0);
        m.extend([0u8; 3]);
        m.extend(u32::MAX.to_le_bytes());
        let e = decode(&s, &m).unwrap_err();
        assert!(e.message.contains("elements"), "{e}");
    }
}
