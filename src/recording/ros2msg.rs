//! ROS 2 message definitions (`ros2msg` schema text, as MCAP files embed
//! them), parsed into types the CDR decoder ([`super::cdr`]) walks.
//!
//! The schema text is the root type's definition followed by its
//! dependencies, each after a line of `=` and a `MSG: pkg/Type` line.
//! Supported: all primitive types, `string`/`wstring` (also bounded
//! `string<=N`), fixed `T[N]`, bounded `T[<=N]` and unbounded `T[]` arrays,
//! nested types by full (`pkg/Type`, `pkg/msg/Type`) or package-relative name,
//! constants and default values (ignored), and the well-known
//! `builtin_interfaces/Time`/`Duration` and `std_msgs/Header` when the file
//! does not spell them out.

use std::collections::HashMap;

/// A primitive field type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prim {
    Bool,
    Byte,
    Char,
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
    String,
    WString,
}

impl Prim {
    fn parse(name: &str) -> Option<Prim> {
        Some(match name {
            "bool" => Prim::Bool,
            "byte" => Prim::Byte,
            "char" => Prim::Char,
            "int8" => Prim::I8,
            "uint8" => Prim::U8,
            "int16" => Prim::I16,
            "uint16" => Prim::U16,
            "int32" => Prim::I32,
            "uint32" => Prim::U32,
            "int64" => Prim::I64,
            "uint64" => Prim::U64,
            "float32" => Prim::F32,
            "float64" => Prim::F64,
            "string" => Prim::String,
            "wstring" => Prim::WString,
            _ => return None,
        })
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FieldType {
    Prim(Prim),
    /// A nested message, by its normalized full name `pkg/Type`.
    Msg(String),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArrayKind {
    Single,
    Fixed(usize),
    Bounded(usize),
    Unbounded,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: String,
    pub ty: FieldType,
    pub array: ArrayKind,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MsgDef {
    pub name: String,
    pub fields: Vec<Field>,
}

/// A parsed schema: the root type and every type it uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MsgSchema {
    pub root: String,
    pub defs: HashMap<String, MsgDef>,
}

/// A schema-text error: line (1-based) and what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("ros2msg schema line {line}: {message}")]
pub struct SchemaError {
    pub line: usize,
    pub message: String,
}

/// `pkg/msg/Type` → `pkg/Type`.
pub fn normalize(name: &str) -> String {
    let parts: Vec<&str> = name.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", ty] => format!("{pkg}/{ty}"),
        _ => name.to_string(),
    }
}

fn package_of(name: &str) -> Option<&str> {
    name.split('/').next().filter(|_| name.contains('/'))
}

fn parse_def(name: &str, lines: &[(usize, &str)]) -> Result<MsgDef, SchemaError> {
    let pkg = package_of(name).map(str::to_string);
    let mut fields = Vec::new();
    for &(line_no, raw) in lines {
        let line = match raw.find('#') {
            Some(i) => &raw[..i],
            None => raw,
        }
        .trim();
        if line.is_empty() {
            continue;
        }
        let mut it = line.split_whitespace();
        let (Some(ty_text), Some(name_text)) = (it.next(), it.next()) else {
            return Err(SchemaError {
                line: line_no,
                message: format!("expected 'TYPE NAME', found '{line}'"),
            });
        };
        // constants: `int32 FOO=1` or `string S = "x"`
        if name_text.contains('=') || it.clone().next().is_some_and(|t| t.starts_with('=')) {
            continue;
        }
        let (base, array) = match ty_text.find('[') {
            Some(i) => {
                let inner = ty_text[i + 1..]
                    .strip_suffix(']')
                    .ok_or_else(|| SchemaError {
                        line: line_no,
                        message: format!("expected ']' closing the array type '{ty_text}'"),
                    })?;
                let kind = if inner.is_empty() {
                    ArrayKind::Unbounded
                } else if let Some(n) = inner.strip_prefix("<=") {
                    ArrayKind::Bounded(n.parse().map_err(|_| SchemaError {
                        line: line_no,
                        message: format!("expected an array bound, found '{n}'"),
                    })?)
                } else {
                    ArrayKind::Fixed(inner.parse().map_err(|_| SchemaError {
                        line: line_no,
                        message: format!("expected an array size, found '{inner}'"),
                    })?)
                };
                (&ty_text[..i], kind)
            }
            None => (ty_text, ArrayKind::Single),
        };
        // bounded strings: string<=10
        let base = match base.find("<=") {
            Some(i) => &base[..i],
            None => base,
        };
        let ty = match Prim::parse(base) {
            Some(p) => FieldType::Prim(p),
            None if base == "Header" => FieldType::Msg("std_msgs/Header".into()),
            None if base.contains('/') => FieldType::Msg(normalize(base)),
            None => match &pkg {
                Some(p) => FieldType::Msg(format!("{p}/{base}")),
                None => FieldType::Msg(base.to_string()),
            },
        };
        fields.push(Field {
            name: name_text.to_string(),
            ty,
            array,
        });
    }
    Ok(MsgDef {
        name: name.to_string(),
        fields,
    })
}

fn builtin(name: &str) -> Option<MsgDef> {
    let f = |n: &str, p: Prim| Field {
        name: n.into(),
        ty: FieldType::Prim(p),
        array: ArrayKind::Single,
    };
    let fields = match name {
        "builtin_interfaces/Time" | "builtin_interfaces/Duration" => {
            vec![f("sec", Prim::I32), f("nanosec", Prim::U32)]
        }
        "std_msgs/Header" => vec![
            Field {
                name: "stamp".into(),
                ty: FieldType::Msg("builtin_interfaces/Time".into()),
                array: ArrayKind::Single,
            },
            f("frame_id", Prim::String),
        ],
        _ => return None,
    };
    Some(MsgDef {
        name: name.into(),
        fields,
    })
}

impl MsgSchema {
    /// Parses schema text for the root type `root_name` (e.g. `fdr_msgs/msg/Attitude`).
    pub fn parse(root_name: &str, text: &str) -> Result<MsgSchema, SchemaError> {
        let root = normalize(root_name);
        let mut defs = HashMap::new();
        let mut current = root.clone();
        let mut lines: Vec<(usize, &str)> = Vec::new();
        let mut after_separator = false;
        for (i, line) in text.lines().enumerate() {
            let line_no = i + 1;
            let t = line.trim();
            if t.len() >= 3 && t.chars().all(|c| c == '=') {
                let def = parse_def(&current, &lines)?;
                defs.insert(current.clone(), def);
                lines.clear();
                after_separator = true;
                continue;
            }
            if after_separator {
                if let Some(name) = t.strip_prefix("MSG:") {
                    current = normalize(name.trim());
                    after_separator = false;
                    continue;
                }
                if t.is_empty() {
                    continue;
                }
                return Err(SchemaError {
                    line: line_no,
                    message: format!("expected 'MSG: pkg/Type' after the separator, found '{t}'"),
                });
            }
            lines.push((line_no, line));
        }
        let def = parse_def(&current, &lines)?;
        defs.insert(current, def);
        for b in [
            "builtin_interfaces/Time",
            "builtin_interfaces/Duration",
            "std_msgs/Header",
        ] {
            if !defs.contains_key(b)
                && let Some(d) = builtin(b)
            {
                defs.insert(b.to_string(), d);
            }
        }
        let schema = MsgSchema { root, defs };
        schema.check()?;
        Ok(schema)
    }

    /// Every nested type must be defined, and types must not contain themselves.
    fn check(&self) -> Result<(), SchemaError> {
        fn visit(s: &MsgSchema, name: &str, stack: &mut Vec<String>) -> Result<(), SchemaError> {
            if stack.iter().any(|n| n == name) {
                return Err(SchemaError {
                    line: 0,
                    message: format!("type '{name}' contains itself"),
                });
            }
            let def = s.defs.get(name).ok_or_else(|| SchemaError {
                line: 0,
                message: format!(
                    "type '{name}' is used but not defined (expected a 'MSG: {name}' section)"
                ),
            })?;
            stack.push(name.to_string());
            for f in &def.fields {
                if let FieldType::Msg(m) = &f.ty {
                    visit(s, m, stack)?;
                }
            }
            stack.pop();
            Ok(())
        }
        visit(self, &self.root, &mut Vec::new())
    }

    pub fn def(&self, name: &str) -> Option<&MsgDef> {
        self.defs.get(name)
    }
}

/// One step of a compiled field path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    Field(usize),
    Index(usize),
}

/// Splits `a.b[2].c` into names and indexes.
pub fn split_path(path: &str) -> Option<Vec<PathPart>> {
    let mut out = Vec::new();
    for seg in path.split('.') {
        let (name, mut rest) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg, ""),
        };
        if name.is_empty() {
            return None;
        }
        out.push(PathPart::Name(name.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']')?;
            let idx: usize = rest.get(1..close)?.parse().ok()?;
            out.push(PathPart::Index(idx));
            rest = &rest[close + 1..];
        }
    }
    Some(out)
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathPart {
    Name(String),
    Index(usize),
}

impl MsgSchema {
    /// Compiles a field path against the root type.
    pub fn compile_path(&self, path: &str) -> Result<Vec<Step>, String> {
        let parts = split_path(path).ok_or_else(|| {
            format!("'{path}' is not a field path (expected names joined by '.', with [i] indexes)")
        })?;
        let mut steps = Vec::new();
        let mut ty = FieldType::Msg(self.root.clone());
        let mut array = ArrayKind::Single;
        for part in parts {
            match part {
                PathPart::Name(n) => {
                    let FieldType::Msg(m) = &ty else {
                        return Err(format!("'{path}': '{n}' is inside a primitive field"));
                    };
                    if array != ArrayKind::Single {
                        return Err(format!("'{path}': '{n}' needs an index before it"));
                    }
                    let def = self
                        .def(m)
                        .ok_or_else(|| format!("type '{m}' not defined"))?;
                    let (i, f) = def
                        .fields
                        .iter()
                        .enumerate()
                        .find(|(_, f)| f.name == n)
                        .ok_or_else(|| {
                            format!(
                                "'{path}': type '{m}' has no field '{n}' (fields: {})",
                                def.fields
                                    .iter()
                                    .map(|f| f.name.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            )
                        })?;
                    steps.push(Step::Field(i));
                    ty = f.ty.clone();
                    array = f.array;
                }
                PathPart::Index(k) => {
                    match array {
                        ArrayKind::Single => {
                            return Err(format!(
                                "'{path}': index [{k}] on a field that is not an array"
                            ));
                        }
                        ArrayKind::Fixed(n) if k >= n => {
                            return Err(format!("'{path}': index [{k}] past the array size {n}"));
                        }
                        _ => {}
                    }
                    steps.push(Step::Index(k));
                    array = ArrayKind::Single;
                }
            }
        }
        Ok(steps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_nested_arrays_constants_and_dependencies() {
        let text = "# comment\nint32 MODE_A=1\nbuiltin_interfaces/Time stamp\nfloat64[3] v  # vector\nInner[] items\nstring<=8 tag\nuint8[<=4] raw\nfloat32 gain 1.5\n\
                    ================================================================================\n\
                    MSG: pkg/Inner\nstring name\nfloat64 value\n";
        let s = MsgSchema::parse("pkg/msg/Outer", text).unwrap();
        let d = s.def("pkg/Outer").unwrap();
        let names: Vec<&str> = d.fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["stamp", "v", "items", "tag", "raw", "gain"]);
        assert_eq!(d.fields[1].array, ArrayKind::Fixed(3));
        assert_eq!(d.fields[2].ty, FieldType::Msg("pkg/Inner".into()));
        assert_eq!(d.fields[4].array, ArrayKind::Bounded(4));
        assert_eq!(
            s.compile_path("items[2].value").unwrap(),
            vec![Step::Field(2), Step::Index(2), Step::Field(1)]
        );
        assert!(
            s.compile_path("v[3]")
                .unwrap_err()
                .contains("past the array size")
        );
        assert!(
            s.compile_path("nope")
                .unwrap_err()
                .contains("fields: stamp, v")
        );
        assert_eq!(
            s.compile_path("stamp.nanosec").unwrap(),
            vec![Step::Field(0), Step::Field(1)]
        );
    }

    #[test]
    fn undefined_types_are_errors() {
        let e = MsgSchema::parse("a/B", "c/D x\n").unwrap_err();
        assert!(e.message.contains("'c/D' is used but not defined"), "{e}");
        let e = MsgSchema::parse("a/B", "float64\n").unwrap_err();
        assert_eq!(e.line, 1);
    }
}
