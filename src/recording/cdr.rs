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
//!
//! A type with no string and no sequence anywhere has every field at a fixed
//! offset: a [`Selector`] then loads its fields directly from a message that
//! holds the whole type (issue 4, "Speed"), and walks only the others.

use super::ros2msg::{ArrayKind, FieldType, MsgSchema, Prim, Step};
use std::collections::HashMap;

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
    /// A reader after the 4-byte encapsulation header, or why the header is wrong.
    fn open(data: &'a [u8]) -> Result<Reader<'a>, CdrError> {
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
        Ok(Reader {
            buf: data,
            pos: 4,
            origin: 4,
            little,
        })
    }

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
        if let Some((size, what)) = fixed_size(p) {
            if size > 1 {
                self.align(size);
            }
            return Ok(fixed_value(p, self.take(size, what)?, self.little));
        }
        if p == Prim::WString {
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
            return Ok(Value::Str(s));
        }
        let n = self.u32("string length")? as usize;
        let bytes = self.take(n, "string")?;
        let bytes = bytes.strip_suffix(&[0]).unwrap_or(bytes);
        Ok(Value::Str(String::from_utf8_lossy(bytes).into_owned()))
    }

    /// Passes over `n` primitives without decoding them: the same bounds checks,
    /// errors and final position as reading them one by one.
    fn skip_prims(&mut self, p: Prim, n: usize) -> Result<(), CdrError> {
        let Some((size, what)) = fixed_size(p) else {
            for _ in 0..n {
                let (len, what) = match p {
                    Prim::WString => (self.u32("wstring length")? as usize, "wstring"),
                    _ => (self.u32("string length")? as usize, "string"),
                };
                let bytes = if p == Prim::WString {
                    len.saturating_mul(4)
                } else {
                    len
                };
                self.take(bytes, what)?;
            }
            return Ok(());
        };
        if n == 0 {
            return Ok(());
        }
        if size > 1 {
            // every element after the first is aligned too: size = alignment ≤ 8
            self.align(size);
        }
        let left = self.buf.len().saturating_sub(self.pos);
        if left / size >= n {
            self.pos += n * size;
            return Ok(());
        }
        self.pos += (left / size) * size;
        self.take(size, what).map(|_| ())
    }

    /// Reads one value of type `ty`: builds it (`Want::Build`), passes over it
    /// (`Want::Skip`), or walks it for the selector's node, storing the values of
    /// the paths that end there or below.
    fn read(
        &mut self,
        sel: &Selector,
        ty: &Ty,
        depth: usize,
        want: Want,
        out: &mut [Option<Value>],
    ) -> Result<Option<Value>, CdrError> {
        if let Want::Node(k) = want
            && sel.nodes[k].ends_here()
        {
            let v = self.read(sel, ty, depth, Want::Build, out)?;
            sel.nodes[k].store(v, out);
            return Ok(None);
        }
        let i = match ty {
            Ty::Prim(p) => {
                if want == Want::Build {
                    return Ok(Some(self.prim(*p)?));
                }
                self.skip_prims(*p, 1)?;
                return Ok(None);
            }
            Ty::Msg(i) => *i,
            Ty::Missing(name) => {
                if depth > MAX_DEPTH {
                    return Err(self.err("types nested deeper than 64"));
                }
                return Err(self.err(format!("type '{name}' not in the schema")));
            }
        };
        if depth > MAX_DEPTH {
            return Err(self.err("types nested deeper than 64"));
        }
        let def = &sel.types[i];
        let mut fields = Vec::new();
        if want == Want::Build {
            fields.reserve_exact(def.len());
        }
        for (j, f) in def.iter().enumerate() {
            let inner = match want {
                Want::Node(k) => sel.nodes[k]
                    .child(Step::Field(j))
                    .map_or(Want::Skip, Want::Node),
                other => other,
            };
            let v = match f.array {
                ArrayKind::Single => self.read(sel, &f.ty, depth + 1, inner, out)?,
                ArrayKind::Fixed(n) => self.read_n(sel, &f.ty, n, depth, inner, out)?,
                ArrayKind::Bounded(max) => {
                    let n = self.u32("sequence length")? as usize;
                    if n > max {
                        return Err(self.err(format!(
                            "sequence '{}' has {n} elements, more than its bound {max}",
                            f.name
                        )));
                    }
                    self.read_n(sel, &f.ty, n, depth, inner, out)?
                }
                ArrayKind::Unbounded => {
                    let n = self.u32("sequence length")? as usize;
                    self.read_n(sel, &f.ty, n, depth, inner, out)?
                }
            };
            fields.extend(v);
        }
        Ok((want == Want::Build).then_some(Value::Struct(fields)))
    }

    /// Reads an array of `n` values of type `ty`, as [`Reader::read`] does one.
    fn read_n(
        &mut self,
        sel: &Selector,
        ty: &Ty,
        n: usize,
        depth: usize,
        want: Want,
        out: &mut [Option<Value>],
    ) -> Result<Option<Value>, CdrError> {
        if let Want::Node(k) = want
            && sel.nodes[k].ends_here()
        {
            let v = self.read_n(sel, ty, n, depth, Want::Build, out)?;
            sel.nodes[k].store(v, out);
            return Ok(None);
        }
        // every element takes at least one byte: refuse counts past the end
        let left = self.buf.len().saturating_sub(self.pos);
        if n > left {
            return Err(self.err(format!(
                "array of {n} elements, but only {left} bytes are left"
            )));
        }
        match (want, ty) {
            (Want::Build, _) => {
                let mut xs = Vec::with_capacity(n);
                for _ in 0..n {
                    xs.extend(self.read(sel, ty, depth + 1, Want::Build, out)?);
                }
                Ok(Some(Value::Array(xs)))
            }
            (Want::Skip, Ty::Prim(p)) => {
                self.skip_prims(*p, n)?;
                Ok(None)
            }
            (Want::Skip, _) => {
                for _ in 0..n {
                    self.read(sel, ty, depth + 1, Want::Skip, out)?;
                }
                Ok(None)
            }
            (Want::Node(k), _) => {
                for e in 0..n {
                    let inner = sel.nodes[k]
                        .child(Step::Index(e))
                        .map_or(Want::Skip, Want::Node);
                    self.read(sel, ty, depth + 1, inner, out)?;
                }
                Ok(None)
            }
        }
    }
}

/// Nesting (types and arrays) refused beyond this depth.
const MAX_DEPTH: usize = 64;

/// Size in bytes (also its alignment) and the error name of a fixed-size primitive.
fn fixed_size(p: Prim) -> Option<(usize, &'static str)> {
    Some(match p {
        Prim::Bool => (1, "bool"),
        Prim::Byte | Prim::U8 | Prim::Char => (1, "uint8"),
        Prim::I8 => (1, "int8"),
        Prim::I16 => (2, "int16"),
        Prim::U16 => (2, "uint16"),
        Prim::I32 => (4, "int32"),
        Prim::U32 => (4, "uint32"),
        Prim::I64 => (8, "int64"),
        Prim::U64 => (8, "uint64"),
        Prim::F32 => (4, "float32"),
        Prim::F64 => (8, "float64"),
        Prim::String | Prim::WString => return None,
    })
}

/// A fixed-size primitive's value from its `fixed_size` bytes in the
/// message's byte order.
fn fixed_value(p: Prim, b: &[u8], little: bool) -> Value {
    fn array<const N: usize>(b: &[u8], little: bool) -> [u8; N] {
        let mut a = [0u8; N];
        a.copy_from_slice(&b[..N]);
        if !little {
            a.reverse();
        }
        a
    }
    match p {
        Prim::Bool => Value::Bool(b[0] != 0),
        Prim::Byte | Prim::U8 | Prim::Char => Value::UInt(u64::from(b[0])),
        Prim::I8 => Value::Int(i64::from(b[0] as i8)),
        Prim::I16 => Value::Int(i64::from(i16::from_le_bytes(array(b, little)))),
        Prim::U16 => Value::UInt(u64::from(u16::from_le_bytes(array(b, little)))),
        Prim::I32 => Value::Int(i64::from(i32::from_le_bytes(array(b, little)))),
        Prim::U32 => Value::UInt(u64::from(u32::from_le_bytes(array(b, little)))),
        Prim::I64 => Value::Int(i64::from_le_bytes(array(b, little))),
        Prim::U64 => Value::UInt(u64::from_le_bytes(array(b, little))),
        Prim::F32 => Value::Float(f64::from(f32::from_le_bytes(array(b, little)))),
        Prim::F64 => Value::Float(f64::from_le_bytes(array(b, little))),
        // not fixed-size: never asked for (see `fixed_size`)
        Prim::String | Prim::WString => Value::Str(String::new()),
    }
}

/// What [`Reader::read`] does with a value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Want {
    Build,
    Skip,
    /// Walk it for this selector node.
    Node(usize),
}

/// A field type with nested types by index into [`Selector::types`].
#[derive(Debug, Clone)]
enum Ty {
    Prim(Prim),
    Msg(usize),
    /// A type the schema does not define: an error when a message reaches it.
    Missing(String),
}

#[derive(Debug, Clone)]
struct CompiledField {
    name: String,
    ty: Ty,
    array: ArrayKind,
}

/// One node of the selector's path trie.
#[derive(Debug, Clone, Default)]
struct Node {
    /// Paths that end at this value.
    ends: Vec<usize>,
    /// Paths that pass through it, with their remaining steps (read from the
    /// built value when some path also ends here).
    below: Vec<(usize, Vec<Step>)>,
    children: Vec<(Step, usize)>,
}

impl Node {
    fn ends_here(&self) -> bool {
        !self.ends.is_empty()
    }

    fn child(&self, step: Step) -> Option<usize> {
        self.children
            .iter()
            .find(|(s, _)| *s == step)
            .map(|(_, k)| *k)
    }

    fn store(&self, v: Option<Value>, out: &mut [Option<Value>]) {
        let Some(v) = v else { return };
        for (id, rest) in &self.below {
            out[*id] = v.get(rest).cloned();
        }
        if let Some((last, others)) = self.ends.split_last() {
            for id in others {
                out[*id] = Some(v.clone());
            }
            out[*last] = Some(v);
        }
    }
}

/// A schema compiled for decoding the values at a set of field paths
/// ([`MsgSchema::compile_path`]) out of each message: nested types by index,
/// and the paths as a trie, so that a message is walked once, the wanted
/// values are built and everything else is only passed over (with the same
/// bounds checks and errors as a full decode) — no value tree per message.
#[derive(Debug, Clone)]
pub struct Selector {
    types: Vec<Vec<CompiledField>>,
    root: Ty,
    nodes: Vec<Node>,
    n_paths: usize,
    /// The paths' offsets when the type has a fixed layout and every path
    /// ends at a primitive.
    fixed: Option<FixedLayout>,
}

/// Where each selected primitive lies in a message whose type holds no
/// string and no sequence anywhere: every field is then at the same offset
/// in every message, so a message that holds the whole type is read by
/// direct loads at those offsets — the values the walk gives, and the walk
/// could not fail on it (issue 4, "Speed": the ~40-byte FDR messages spent
/// most of their time in the walk). A shorter message, or one with another
/// header, goes through the walk, which reports the error.
#[derive(Debug, Clone)]
struct FixedLayout {
    /// Bytes of the type after the 4-byte encapsulation header.
    size: usize,
    /// Per path: the primitive's offset after the header and its type, or
    /// `None` when the path indexes past a fixed array (no value there).
    leaves: Vec<Option<(usize, Prim)>>,
}

/// Most type steps a layout is worked out in (a huge fixed array of
/// structs walks the ordinary way instead).
const LAYOUT_BUDGET: usize = 1 << 16;

/// `pos` rounded up to a multiple of `align` (a primitive's size, 1 to 8).
fn aligned(pos: usize, align: usize) -> usize {
    pos.div_ceil(align) * align
}

impl FixedLayout {
    fn new(types: &[Vec<CompiledField>], root: &Ty, paths: &[Vec<Step>]) -> Option<FixedLayout> {
        let mut budget = LAYOUT_BUDGET;
        let size = Self::end(types, root, 0, 0, &mut budget)?;
        let leaves = paths
            .iter()
            .map(|p| Self::leaf(types, root, p, 0, 0, &mut budget))
            .collect::<Option<Vec<_>>>()?;
        // every load lies inside the type (what makes them in bounds)
        let inside = leaves
            .iter()
            .flatten()
            .all(|(offset, p)| fixed_size(*p).is_some_and(|(n, _)| offset + n <= size));
        inside.then_some(FixedLayout { size, leaves })
    }

    /// Where a value of `ty` read at `pos` (after the header) at nesting
    /// `depth` ends; `None` when its size is not fixed, or the walk would
    /// refuse it at any length (too deep, a type the schema lacks).
    fn end(
        types: &[Vec<CompiledField>],
        ty: &Ty,
        pos: usize,
        depth: usize,
        budget: &mut usize,
    ) -> Option<usize> {
        *budget = budget.checked_sub(1)?;
        match ty {
            Ty::Prim(p) => {
                let (size, _) = fixed_size(*p)?;
                aligned(pos, size).checked_add(size)
            }
            Ty::Msg(i) if depth <= MAX_DEPTH => types[*i].iter().try_fold(pos, |at, f| {
                Self::field_end(types, f, at, depth + 1, budget)
            }),
            _ => None,
        }
    }

    /// Where field `f` (an element or a fixed array) read at `pos` ends.
    fn field_end(
        types: &[Vec<CompiledField>],
        f: &CompiledField,
        pos: usize,
        depth: usize,
        budget: &mut usize,
    ) -> Option<usize> {
        match f.array {
            ArrayKind::Single => Self::end(types, &f.ty, pos, depth, budget),
            ArrayKind::Fixed(n) => Self::end_n(types, &f.ty, n, pos, depth, budget),
            ArrayKind::Bounded(_) | ArrayKind::Unbounded => None,
        }
    }

    /// Where `n` consecutive values of `ty` read at `pos` end.
    fn end_n(
        types: &[Vec<CompiledField>],
        ty: &Ty,
        n: usize,
        pos: usize,
        depth: usize,
        budget: &mut usize,
    ) -> Option<usize> {
        if n == 0 {
            return Some(pos);
        }
        if let Ty::Prim(p) = ty {
            let (size, _) = fixed_size(*p)?;
            return aligned(pos, size).checked_add(size.checked_mul(n)?);
        }
        let mut at = pos;
        for _ in 0..n {
            let next = Self::end(types, ty, at, depth, budget)?;
            // the walk refuses more elements than bytes left: an empty
            // struct's array is left to it
            if next == at {
                return None;
            }
            at = next;
        }
        Some(at)
    }

    /// The offset and type of the primitive at `steps` below a value of `ty`
    /// read at `pos`: `Some(None)` for an index past a fixed array, `None`
    /// when the path does not end at a fixed-size primitive.
    fn leaf(
        types: &[Vec<CompiledField>],
        ty: &Ty,
        steps: &[Step],
        pos: usize,
        depth: usize,
        budget: &mut usize,
    ) -> Option<Option<(usize, Prim)>> {
        let Some((step, rest)) = steps.split_first() else {
            let Ty::Prim(p) = ty else { return None };
            let (size, _) = fixed_size(*p)?;
            return Some(Some((aligned(pos, size), *p)));
        };
        let (Step::Field(j), Ty::Msg(i)) = (step, ty) else {
            return None;
        };
        if depth > MAX_DEPTH {
            return None;
        }
        let fields = &types[*i];
        let f = fields.get(*j)?;
        let start = fields[..*j].iter().try_fold(pos, |at, g| {
            Self::field_end(types, g, at, depth + 1, budget)
        })?;
        match (f.array, rest.split_first()) {
            (ArrayKind::Single, _) => Self::leaf(types, &f.ty, rest, start, depth + 1, budget),
            (ArrayKind::Fixed(n), Some((Step::Index(e), rest))) => {
                if *e >= n {
                    return Some(None);
                }
                let at = Self::end_n(types, &f.ty, *e, start, depth + 1, budget)?;
                Self::leaf(types, &f.ty, rest, at, depth + 1, budget)
            }
            _ => None,
        }
    }
}

impl Selector {
    pub fn new(schema: &MsgSchema, paths: &[Vec<Step>]) -> Selector {
        let mut index: HashMap<String, usize> = Default::default();
        let mut order: Vec<String> = Vec::new();
        let resolve = |name: &str, index: &mut HashMap<String, usize>, order: &mut Vec<String>| {
            if schema.def(name).is_none() {
                return Ty::Missing(name.to_string());
            }
            let next = index.len();
            let i = *index.entry(name.to_string()).or_insert(next);
            if i == next {
                order.push(name.to_string());
            }
            Ty::Msg(i)
        };
        let root = resolve(&schema.root, &mut index, &mut order);
        let mut types = Vec::new();
        while types.len() < order.len() {
            let name = order[types.len()].clone();
            let fields = schema
                .def(&name)
                .map(|d| d.fields.as_slice())
                .unwrap_or_default()
                .iter()
                .map(|f| CompiledField {
                    name: f.name.clone(),
                    ty: match &f.ty {
                        FieldType::Prim(p) => Ty::Prim(*p),
                        FieldType::Msg(m) => resolve(m, &mut index, &mut order),
                    },
                    array: f.array,
                })
                .collect();
            types.push(fields);
        }
        let mut nodes = vec![Node::default()];
        for (id, path) in paths.iter().enumerate() {
            let mut k = 0;
            for (d, step) in path.iter().enumerate() {
                nodes[k].below.push((id, path[d..].to_vec()));
                k = match nodes[k].child(*step) {
                    Some(c) => c,
                    None => {
                        nodes.push(Node::default());
                        let c = nodes.len() - 1;
                        nodes[k].children.push((*step, c));
                        c
                    }
                };
            }
            nodes[k].ends.push(id);
        }
        let fixed = FixedLayout::new(&types, &root, paths);
        Selector {
            types,
            root,
            nodes,
            n_paths: paths.len(),
            fixed,
        }
    }

    /// How many paths it selects (the length `decode`'s output needs).
    pub fn n_paths(&self) -> usize {
        self.n_paths
    }

    /// Decodes one CDR message of the schema's root type into `out` (one slot per
    /// path, `None` where the message has no such value, e.g. an index past a
    /// sequence's length). The whole message is checked, not only the wanted part:
    /// a message damaged anywhere is an error, as with [`decode`].
    pub fn decode(&self, data: &[u8], out: &mut [Option<Value>]) -> Result<(), CdrError> {
        if let Some(layout) = &self.fixed
            && out.len() == self.n_paths
            && data.len().saturating_sub(4) >= layout.size
            && data[0] == 0
            && data[1] <= 1
        {
            let little = data[1] == 1;
            for (slot, leaf) in out.iter_mut().zip(&layout.leaves) {
                *slot = leaf.map(|(offset, p)| fixed_value(p, &data[4 + offset..], little));
            }
            return Ok(());
        }
        for slot in out.iter_mut() {
            *slot = None;
        }
        if out.len() < self.n_paths {
            return Err(CdrError {
                offset: 0,
                message: format!("{} output slots for {} paths", out.len(), self.n_paths),
            });
        }
        let mut r = Reader::open(data)?;
        r.read(self, &self.root, 0, Want::Node(0), out)?;
        Ok(())
    }
}

/// Decodes one CDR message of the schema's root type.
pub fn decode(schema: &MsgSchema, data: &[u8]) -> Result<Value, CdrError> {
    let sel = Selector::new(schema, &[Vec::new()]);
    let mut out = [None];
    sel.decode(data, &mut out)?;
    out[0].take().ok_or_else(|| CdrError {
        offset: 0,
        message: "no value decoded".into(),
    })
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

    /// A xorshift64 generator from `state` (repeatable random test inputs).
    fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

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

    /// A value of type `ty` with random contents (sizes small, counts within bounds).
    fn random_value(s: &MsgSchema, ty: &FieldType, next: &mut impl FnMut() -> u64) -> Value {
        match ty {
            FieldType::Prim(p) => {
                let r = next();
                match p {
                    Prim::Bool => Value::Bool(r.is_multiple_of(2)),
                    Prim::Byte | Prim::U8 | Prim::Char => Value::UInt(r % 256),
                    Prim::I8 => Value::Int((r % 256) as i64 - 128),
                    Prim::I16 => Value::Int((r % 65536) as i64 - 32768),
                    Prim::U16 => Value::UInt(r % 65536),
                    Prim::I32 => Value::Int(i64::from(r as i32)),
                    Prim::U32 => Value::UInt(u64::from(r as u32)),
                    Prim::I64 => Value::Int((r >> 12) as i64 - (1 << 51)),
                    Prim::U64 => Value::UInt(r >> 12),
                    Prim::F32 | Prim::F64 => Value::Float((r % 4001) as f64 / 8.0 - 250.0),
                    Prim::String | Prim::WString => {
                        Value::Str("abcdefg"[..(r % 8) as usize].to_string())
                    }
                }
            }
            FieldType::Msg(m) => {
                let def = s.def(m).unwrap();
                let fields = def
                    .fields
                    .iter()
                    .map(|f| {
                        let n = match f.array {
                            ArrayKind::Single => return random_value(s, &f.ty, next),
                            ArrayKind::Fixed(n) => n,
                            ArrayKind::Bounded(max) => next() as usize % (max + 1),
                            ArrayKind::Unbounded => next() as usize % 4,
                        };
                        Value::Array((0..n).map(|_| random_value(s, &f.ty, next)).collect())
                    })
                    .collect();
                Value::Struct(fields)
            }
        }
    }

    #[test]
    fn selected_paths_agree_with_the_full_decode() {
        // every kind of field; paths to primitives, to structs, to array elements,
        // and paths that end where others pass through ("stamp" and "stamp.sec")
        let s = MsgSchema::parse(
            "t/msg/M",
            "builtin_interfaces/Time stamp\nuint8 flag\nfloat64 x\nstring name\nint16[] seq\nInner[2] pair\nfloat64[3] v3\nfloat32[<=4] small\nbool ok\nInner[] list\nint64 last\n====\nMSG: t/Inner\nfloat32 a\nstring b\nuint64[] c\nint8 d\n",
        )
        .unwrap();
        let names = [
            "stamp",
            "stamp.sec",
            "flag",
            "x",
            "name",
            "seq[1]",
            "pair[0].a",
            "pair[1].b",
            "pair",
            "v3[2]",
            "small[3]",
            "ok",
            "list[1].c[0]",
            "list[0]",
            "last",
        ];
        let steps: Vec<Vec<Step>> = names.iter().map(|p| s.compile_path(p).unwrap()).collect();
        let sel = Selector::new(&s, &steps);
        let mut next = xorshift(0x9E37_79B9_7F4A_7C15u64);
        let mut out = vec![None; steps.len()];
        let (mut intact, mut damaged, mut compared) = (0, 0, 0);
        for i in 0..4000 {
            let v = random_value(&s, &FieldType::Msg(s.root.clone()), &mut next);
            let mut m = encode(&s, &v, i % 3 != 0).unwrap();
            match next() % 4 {
                0 => m.truncate(next() as usize % (m.len() + 1)),
                1 => {
                    let k = next() as usize % m.len();
                    m[k] ^= 1 << (next() % 8);
                }
                _ => {}
            }
            match (decode(&s, &m), sel.decode(&m, &mut out)) {
                (Ok(tree), Ok(())) => {
                    intact += 1;
                    for (k, path) in steps.iter().enumerate() {
                        assert_eq!(out[k].as_ref(), tree.get(path), "message {i}, {}", names[k]);
                        compared += usize::from(out[k].is_some());
                    }
                }
                (Err(a), Err(b)) => {
                    damaged += 1;
                    assert_eq!(a, b, "message {i}");
                }
                (a, b) => panic!("message {i}: full decode {a:?}, selector {b:?}"),
            }
        }
        // both outcomes well represented, and most paths present in intact messages
        assert!(
            intact > 2000 && damaged > 500,
            "{intact} intact, {damaged} damaged"
        );
        assert!(compared > intact * 10, "{compared} values compared");
    }

    #[test]
    fn fixed_layout_loads_agree_with_the_full_decode() {
        // no string, no sequence: every field at a fixed offset; all the
        // fixed-size primitives, nested structs, fixed arrays of primitives
        // and of structs, alignments 1 to 8 in every order
        let s = MsgSchema::parse(
            "t/msg/F",
            "builtin_interfaces/Time stamp\nuint8 flag\nfloat64 x\nint16[3] trio\nInner[2] pair\nbool ok\nfloat32 y\nint64 last\nchar c\nint8 d\nuint16 e\nuint32 f\nuint64 g\nbyte h\nInner[0] none\nuint8[5] five\n====\nMSG: t/Inner\nuint8 a\nfloat64 b\nint32[2] c\n",
        )
        .unwrap();
        let names = [
            "stamp.sec",
            "stamp.nanosec",
            "flag",
            "x",
            "x",
            "trio[0]",
            "trio[2]",
            "pair[1].b",
            "pair[0].c[1]",
            "pair[1].a",
            "ok",
            "y",
            "last",
            "c",
            "d",
            "e",
            "f",
            "g",
            "h",
            "five[4]",
        ];
        let mut steps: Vec<Vec<Step>> = names.iter().map(|p| s.compile_path(p).unwrap()).collect();
        // an index past a fixed array (compile_path refuses it; a selector may get it)
        steps.push(vec![Step::Field(3), Step::Index(3)]);
        let sel = Selector::new(&s, &steps);
        let layout = sel.fixed.as_ref().expect("a fixed layout");
        // the size the encoder writes for the type
        let zero = random_value(&s, &FieldType::Msg(s.root.clone()), &mut || 0);
        assert_eq!(layout.size + 4, encode(&s, &zero, true).unwrap().len());
        let mut next = xorshift(0x2545_F491_4F6C_DD1Du64);
        let mut out = vec![None; steps.len()];
        let (mut loaded, mut walked, mut compared) = (0, 0, 0);
        for i in 0..4000 {
            let v = random_value(&s, &FieldType::Msg(s.root.clone()), &mut next);
            let mut m = encode(&s, &v, i % 3 != 0).unwrap();
            match next() % 5 {
                0 => m.truncate(next() as usize % (m.len() + 1)),
                1 => {
                    let k = next() as usize % m.len();
                    m[k] ^= 1 << (next() % 8);
                }
                2 => m.extend((0..next() % 9).map(|k| k as u8)),
                _ => {}
            }
            let fast = m.len() >= layout.size + 4 && m[0] == 0 && m[1] <= 1;
            match (decode(&s, &m), sel.decode(&m, &mut out)) {
                (Ok(tree), Ok(())) => {
                    for (k, path) in steps.iter().enumerate() {
                        assert_eq!(out[k].as_ref(), tree.get(path), "message {i}, path {k}");
                        compared += usize::from(out[k].is_some());
                    }
                }
                (Err(a), Err(b)) => assert_eq!(a, b, "message {i}"),
                (a, b) => panic!("message {i}: full decode {a:?}, selector {b:?}"),
            }
            if fast {
                loaded += 1;
            } else {
                walked += 1;
            }
        }
        assert!(out[steps.len() - 1].is_none());
        assert!(
            loaded > 2500 && walked > 500,
            "{loaded} loaded, {walked} walked"
        );
        assert!(compared > loaded * 15, "{compared} values compared");
    }

    #[test]
    fn fixed_layout_only_where_every_offset_is_fixed() {
        let paths = |s: &MsgSchema, names: &[&str]| -> Vec<Vec<Step>> {
            names.iter().map(|p| s.compile_path(p).unwrap()).collect()
        };
        let fixed = MsgSchema::parse("t/msg/A", "float64 x\nuint8 k\nfloat32 y\n").unwrap();
        let sel = Selector::new(&fixed, &paths(&fixed, &["y", "x"]));
        let layout = sel.fixed.as_ref().unwrap();
        assert_eq!(layout.size, 16);
        assert_eq!(layout.leaves, [Some((12, Prim::F32)), Some((0, Prim::F64))]);
        // a path to a struct or array, a string or a sequence anywhere in the type
        assert!(Selector::new(&fixed, &[Vec::new()]).fixed.is_none());
        for text in [
            "float64 x\nstring name\n",
            "float64 x\nint16[] seq\n",
            "float64 x\nint16[<=3] seq\n",
            "float64 x\nInner[2] pair\n====\nMSG: t/Inner\nstring s\n",
        ] {
            let s = MsgSchema::parse("t/msg/B", text).unwrap();
            assert!(
                Selector::new(&s, &paths(&s, &["x"])).fixed.is_none(),
                "{text}"
            );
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
