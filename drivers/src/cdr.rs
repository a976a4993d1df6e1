//! A CDR codec driven by parsed `.msg` definitions.
//!
//! The rules rmw uses (plain CDR / XCDR1, little-endian): every primitive is aligned to its own
//! size (1, 2, 4 or 8 bytes) counted from the start of the payload, i.e. after the 4-byte
//! encapsulation header; a string is a u32 length that counts the terminating NUL, the bytes and
//! the NUL; a sequence (`T[]`, `T[<=N]`) is a u32 element count and the elements; a fixed array
//! `T[N]` is the N elements without a count; a nested message is its fields in order (no padding
//! of its own beyond that of its first field). MCAP payloads and DDS samples carry the 4-byte
//! encapsulation header `00 01 00 00` (CDR_LE) in front.
//!
//! Decoding never panics: truncated or garbled bytes give [`DriverError::Truncated`] or
//! [`DriverError::Invalid`] naming the field path (`header.stamp.sec`, `name[2]`).

use crate::msg::{ArrayKind, BaseType, Field, MsgRegistry, Primitive};
use crate::DriverError;

/// The encapsulation header for CDR little-endian.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A dynamically typed message value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    /// `byte`, `char`, `uint8`.
    U8(u8),
    I8(i8),
    I16(i16),
    U16(u16),
    I32(i32),
    U32(u32),
    I64(i64),
    U64(u64),
    F32(f32),
    F64(f64),
    String(String),
    Array(Vec<Value>),
    /// A message: its fields in definition order.
    Struct(Vec<(String, Value)>),
}

impl Value {
    /// The field `name` of a struct value.
    pub fn field(&self, name: &str) -> Option<&Value> {
        match self {
            Value::Struct(f) => f.iter().find(|(n, _)| n == name).map(|(_, v)| v),
            _ => None,
        }
    }
}

/// Encode `value` as message type `type_name` (no encapsulation header).
pub fn encode(reg: &MsgRegistry, type_name: &str, value: &Value) -> Result<Vec<u8>, DriverError> {
    let mut w = Writer { buf: Vec::new() };
    w.message(reg, type_name, value, &mut Path::root())?;
    Ok(w.buf)
}

/// Encode with the 4-byte CDR_LE encapsulation header in front (an MCAP or DDS payload).
pub fn encode_payload(
    reg: &MsgRegistry,
    type_name: &str,
    value: &Value,
) -> Result<Vec<u8>, DriverError> {
    let mut out = CDR_LE_HEADER.to_vec();
    out.extend(encode(reg, type_name, value)?);
    Ok(out)
}

/// Decode message type `type_name` from `bytes` (no encapsulation header). Trailing bytes
/// (padding) are allowed.
pub fn decode(reg: &MsgRegistry, type_name: &str, bytes: &[u8]) -> Result<Value, DriverError> {
    let mut r = Reader { buf: bytes, pos: 0 };
    r.message(reg, type_name, &mut Path::root())
}

/// Decode a payload that starts with the CDR_LE encapsulation header.
pub fn decode_payload(
    reg: &MsgRegistry,
    type_name: &str,
    bytes: &[u8],
) -> Result<Value, DriverError> {
    match bytes.get(..4) {
        Some(h) if h == CDR_LE_HEADER => decode(reg, type_name, &bytes[4..]),
        Some(h) => Err(DriverError::Encapsulation { found: h.to_vec() }),
        None => Err(DriverError::Truncated {
            field: "<encapsulation header>".into(),
            offset: 0,
            need: 4,
            have: bytes.len(),
        }),
    }
}

/// The dotted field path, kept as a stack while walking.
struct Path(Vec<String>);

impl Path {
    fn root() -> Path {
        Path(Vec::new())
    }
    fn show(&self) -> String {
        let mut s = String::new();
        for p in &self.0 {
            if !s.is_empty() && !p.starts_with('[') {
                s.push('.');
            }
            s.push_str(p);
        }
        if s.is_empty() {
            "<message>".into()
        } else {
            s
        }
    }
}

fn unknown(name: &str, path: &Path) -> DriverError {
    DriverError::UnknownType {
        name: name.to_string(),
        used_by: path.show(),
    }
}

struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    fn align(&mut self, n: usize) {
        let pad = (n - self.buf.len() % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend(v.to_le_bytes());
    }

    fn message(
        &mut self,
        reg: &MsgRegistry,
        type_name: &str,
        value: &Value,
        path: &mut Path,
    ) -> Result<(), DriverError> {
        let def = reg.get(type_name).ok_or_else(|| unknown(type_name, path))?;
        let Value::Struct(fields) = value else {
            return Err(DriverError::Encode {
                field: path.show(),
                what: format!("expected a {type_name} struct, got {value:?}"),
            });
        };
        for f in &def.fields {
            path.0.push(f.name.clone());
            let v = fields.iter().find(|(n, _)| *n == f.name).map(|(_, v)| v);
            let Some(v) = v else {
                return Err(DriverError::Encode {
                    field: path.show(),
                    what: "missing".into(),
                });
            };
            self.field(reg, f, v, path)?;
            path.0.pop();
        }
        Ok(())
    }

    fn field(
        &mut self,
        reg: &MsgRegistry,
        f: &Field,
        v: &Value,
        path: &mut Path,
    ) -> Result<(), DriverError> {
        if f.array == ArrayKind::Single {
            return self.element(reg, &f.base, v, path);
        }
        let Value::Array(items) = v else {
            return Err(DriverError::Encode {
                field: path.show(),
                what: format!("expected an array, got {v:?}"),
            });
        };
        match f.array {
            ArrayKind::Fixed(n) if items.len() != n => {
                return Err(DriverError::Encode {
                    field: path.show(),
                    what: format!("fixed array needs {n} elements, has {}", items.len()),
                });
            }
            ArrayKind::Sequence(bound) => {
                if let Some(b) = bound.filter(|b| items.len() > *b) {
                    return Err(DriverError::Encode {
                        field: path.show(),
                        what: format!("{} elements exceed the bound {b}", items.len()),
                    });
                }
                let n = u32::try_from(items.len()).map_err(|_| DriverError::Encode {
                    field: path.show(),
                    what: "too many elements".into(),
                })?;
                self.u32(n);
            }
            _ => {}
        }
        for (i, it) in items.iter().enumerate() {
            path.0.push(format!("[{i}]"));
            self.element(reg, &f.base, it, path)?;
            path.0.pop();
        }
        Ok(())
    }

    fn element(
        &mut self,
        reg: &MsgRegistry,
        base: &BaseType,
        v: &Value,
        path: &mut Path,
    ) -> Result<(), DriverError> {
        let p = match base {
            BaseType::Message(m) => return self.message(reg, m, v, path),
            BaseType::Primitive(p) => *p,
        };
        let bad = |path: &Path| DriverError::Encode {
            field: path.show(),
            what: format!("{v:?} is not a {p:?}"),
        };
        if let Some(size) = p.size() {
            self.align(size);
        }
        match (p, v) {
            (Primitive::Bool, Value::Bool(b)) => self.buf.push(u8::from(*b)),
            (Primitive::Byte | Primitive::Char | Primitive::Uint8, Value::U8(x)) => {
                self.buf.push(*x)
            }
            (Primitive::Int8, Value::I8(x)) => self.buf.extend(x.to_le_bytes()),
            (Primitive::Int16, Value::I16(x)) => self.buf.extend(x.to_le_bytes()),
            (Primitive::Uint16, Value::U16(x)) => self.buf.extend(x.to_le_bytes()),
            (Primitive::Int32, Value::I32(x)) => self.buf.extend(x.to_le_bytes()),
            (Primitive::Uint32, Value::U32(x)) => self.buf.extend(x.to_le_bytes()),
            (Primitive::Int64, Value::I64(x)) => self.buf.extend(x.to_le_bytes()),
            (Primitive::Uint64, Value::U64(x)) => self.buf.extend(x.to_le_bytes()),
            (Primitive::Float32, Value::F32(x)) => self.buf.extend(x.to_le_bytes()),
            (Primitive::Float64, Value::F64(x)) => self.buf.extend(x.to_le_bytes()),
            (Primitive::String(bound), Value::String(s)) => {
                if s.as_bytes().contains(&0) {
                    return Err(DriverError::Encode {
                        field: path.show(),
                        what: "string contains a NUL byte".into(),
                    });
                }
                if let Some(b) = bound {
                    if s.len() > b {
                        return Err(DriverError::Encode {
                            field: path.show(),
                            what: format!("string of {} bytes exceeds the bound {b}", s.len()),
                        });
                    }
                }
                let n = u32::try_from(s.len() + 1).map_err(|_| DriverError::Encode {
                    field: path.show(),
                    what: "string too long".into(),
                })?;
                self.u32(n);
                self.buf.extend(s.as_bytes());
                self.buf.push(0);
            }
            (Primitive::WString(_), _) => {
                return Err(DriverError::Encode {
                    field: path.show(),
                    what: "wstring is not supported".into(),
                })
            }
            _ => return Err(bad(path)),
        }
        Ok(())
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, path: &Path) -> Result<&'a [u8], DriverError> {
        let have = self.buf.len().saturating_sub(self.pos);
        if n > have {
            return Err(DriverError::Truncated {
                field: path.show(),
                offset: self.pos,
                need: n,
                have,
            });
        }
        let buf: &'a [u8] = self.buf;
        let s = &buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn align(&mut self, n: usize, path: &Path) -> Result<(), DriverError> {
        let pad = (n - self.pos % n) % n;
        self.take(pad, path).map(|_| ())
    }
    fn fixed<const N: usize>(&mut self, path: &Path) -> Result<[u8; N], DriverError> {
        self.align(N, path)?;
        let s = self.take(N, path)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }
    fn count(&mut self, path: &Path, min_elem: usize) -> Result<usize, DriverError> {
        let at = self.pos;
        let n = u32::from_le_bytes(self.fixed::<4>(path)?) as usize;
        // Refuse counts the remaining bytes cannot hold before allocating anything.
        let have = self.buf.len().saturating_sub(self.pos);
        if n.saturating_mul(min_elem) > have {
            return Err(DriverError::Truncated {
                field: path.show(),
                offset: at,
                need: n.saturating_mul(min_elem),
                have,
            });
        }
        Ok(n)
    }

    fn message(
        &mut self,
        reg: &MsgRegistry,
        type_name: &str,
        path: &mut Path,
    ) -> Result<Value, DriverError> {
        let def = reg.get(type_name).ok_or_else(|| unknown(type_name, path))?;
        let mut out = Vec::with_capacity(def.fields.len());
        for f in &def.fields {
            path.0.push(f.name.clone());
            let v = self.field(reg, f, path)?;
            path.0.pop();
            out.push((f.name.clone(), v));
        }
        Ok(Value::Struct(out))
    }

    fn field(
        &mut self,
        reg: &MsgRegistry,
        f: &Field,
        path: &mut Path,
    ) -> Result<Value, DriverError> {
        let n = match f.array {
            ArrayKind::Single => return self.element(reg, &f.base, path),
            ArrayKind::Fixed(n) => n,
            ArrayKind::Sequence(bound) => {
                let at = self.pos;
                let n = self.count(path, min_size(&f.base))?;
                if let Some(b) = bound {
                    if n > b {
                        return Err(DriverError::Invalid {
                            field: path.show(),
                            offset: at,
                            what: format!("{n} elements exceed the bound {b}"),
                        });
                    }
                }
                n
            }
        };
        let mut items = Vec::with_capacity(n.min(self.buf.len()));
        for i in 0..n {
            path.0.push(format!("[{i}]"));
            items.push(self.element(reg, &f.base, path)?);
            path.0.pop();
        }
        Ok(Value::Array(items))
    }

    fn element(
        &mut self,
        reg: &MsgRegistry,
        base: &BaseType,
        path: &mut Path,
    ) -> Result<Value, DriverError> {
        let p = match base {
            BaseType::Message(m) => return self.message(reg, m, path),
            BaseType::Primitive(p) => *p,
        };
        Ok(match p {
            Primitive::Bool => {
                let at = self.pos;
                match self.fixed::<1>(path)?[0] {
                    0 => Value::Bool(false),
                    1 => Value::Bool(true),
                    b => {
                        return Err(DriverError::Invalid {
                            field: path.show(),
                            offset: at,
                            what: format!("bool byte is {b}, not 0 or 1"),
                        })
                    }
                }
            }
            Primitive::Byte | Primitive::Char | Primitive::Uint8 => {
                Value::U8(self.fixed::<1>(path)?[0])
            }
            Primitive::Int8 => Value::I8(i8::from_le_bytes(self.fixed(path)?)),
            Primitive::Int16 => Value::I16(i16::from_le_bytes(self.fixed(path)?)),
            Primitive::Uint16 => Value::U16(u16::from_le_bytes(self.fixed(path)?)),
            Primitive::Int32 => Value::I32(i32::from_le_bytes(self.fixed(path)?)),
            Primitive::Uint32 => Value::U32(u32::from_le_bytes(self.fixed(path)?)),
            Primitive::Int64 => Value::I64(i64::from_le_bytes(self.fixed(path)?)),
            Primitive::Uint64 => Value::U64(u64::from_le_bytes(self.fixed(path)?)),
            Primitive::Float32 => Value::F32(f32::from_le_bytes(self.fixed(path)?)),
            Primitive::Float64 => Value::F64(f64::from_le_bytes(self.fixed(path)?)),
            Primitive::String(bound) => {
                let at = self.pos;
                let n = self.count(path, 1)?;
                if n == 0 {
                    return Err(DriverError::Invalid {
                        field: path.show(),
                        offset: at,
                        what: "string length 0 (the NUL must be counted)".into(),
                    });
                }
                let bytes = self.take(n, path)?;
                let (body, nul) = bytes.split_at(n - 1);
                if nul != [0] {
                    return Err(DriverError::Invalid {
                        field: path.show(),
                        offset: at,
                        what: "string does not end in NUL".into(),
                    });
                }
                if let Some(b) = bound {
                    if body.len() > b {
                        return Err(DriverError::Invalid {
                            field: path.show(),
                            offset: at,
                            what: format!("string of {} bytes exceeds the bound {b}", body.len()),
                        });
                    }
                }
                let s = std::str::from_utf8(body).map_err(|e| DriverError::Invalid {
                    field: path.show(),
                    offset: at,
                    what: format!("string is not UTF-8: {e}"),
                })?;
                Value::String(s.to_string())
            }
            Primitive::WString(_) => {
                return Err(DriverError::Invalid {
                    field: path.show(),
                    offset: self.pos,
                    what: "wstring is not supported".into(),
                })
            }
        })
    }
}

/// The fewest bytes one element can take (0 for messages: they may be empty).
fn min_size(base: &BaseType) -> usize {
    match base {
        BaseType::Primitive(Primitive::String(_) | Primitive::WString(_)) => 5,
        BaseType::Primitive(p) => p.size().unwrap_or(1),
        BaseType::Message(_) => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::parse_msg;

    fn reg() -> MsgRegistry {
        MsgRegistry::builtin().expect("builtin")
    }

    #[test]
    fn time_is_two_aligned_words() {
        let v = Value::Struct(vec![
            ("sec".into(), Value::I32(1)),
            ("nanosec".into(), Value::U32(2)),
        ]);
        assert_eq!(
            encode(&reg(), "builtin_interfaces/Time", &v).expect("encode"),
            [1, 0, 0, 0, 2, 0, 0, 0]
        );
    }

    #[test]
    fn alignment_counts_from_payload_start() {
        let mut r = MsgRegistry::new();
        r.add(
            parse_msg(
                "p/T",
                "uint8 a\nfloat64 b\nuint8 c\nuint16 d\nstring s\nuint8 e\nint32[2] f\n",
                "T.msg",
            )
            .expect("parses"),
        );
        let v = Value::Struct(vec![
            ("a".into(), Value::U8(0xaa)),
            ("b".into(), Value::F64(1.0)),
            ("c".into(), Value::U8(0xcc)),
            ("d".into(), Value::U16(0x0201)),
            ("s".into(), Value::String("hi".into())),
            ("e".into(), Value::U8(0xee)),
            (
                "f".into(),
                Value::Array(vec![Value::I32(-1), Value::I32(7)]),
            ),
        ]);
        let b = encode(&r, "p/T", &v).expect("encode");
        #[rustfmt::skip]
        let want: Vec<u8> = vec![
            0xaa, 0, 0, 0, 0, 0, 0, 0,           // a, pad to 8
            0, 0, 0, 0, 0, 0, 0xf0, 0x3f,        // b = 1.0
            0xcc, 0,                             // c, pad to 2
            0x01, 0x02,                          // d
            3, 0, 0, 0, b'h', b'i', 0,           // s: len 3 incl. NUL (offset 20)
            0xee,                                // e (offset 27)
            0xff, 0xff, 0xff, 0xff, 7, 0, 0, 0,  // f: fixed, no count (offset 28)
        ];
        assert_eq!(b, want);
        assert_eq!(decode(&r, "p/T", &b).expect("decode"), v);
    }

    #[test]
    fn truncation_names_the_field() {
        let v = Value::Struct(vec![
            ("sec".into(), Value::I32(1)),
            ("nanosec".into(), Value::U32(2)),
        ]);
        let b = encode(&reg(), "builtin_interfaces/Time", &v).expect("encode");
        let e = decode(&reg(), "builtin_interfaces/Time", &b[..6]).expect_err("truncated");
        assert_eq!(
            e,
            DriverError::Truncated {
                field: "nanosec".into(),
                offset: 4,
                need: 4,
                have: 2
            }
        );
    }

    #[test]
    fn huge_sequence_count_is_refused_without_allocating() {
        // JointState: header (stamp 8 bytes, frame_id ""), then name count 0xffffffff.
        let mut b = vec![0u8; 8];
        b.extend([1, 0, 0, 0, 0]); // frame_id = ""
        b.extend([0, 0, 0]); // pad
        b.extend([0xff, 0xff, 0xff, 0xff]);
        let e = decode(&reg(), "sensor_msgs/JointState", &b).expect_err("count too large");
        assert!(
            matches!(&e, DriverError::Truncated { field, .. } if field == "name"),
            "{e}"
        );
    }

    #[test]
    fn garbled_values_are_invalid_not_panics() {
        let mut r = MsgRegistry::new();
        r.add(parse_msg("p/T", "bool a\nstring s\n", "T.msg").expect("parses"));
        let e = decode(&r, "p/T", &[2]).expect_err("bool 2");
        assert!(
            matches!(&e, DriverError::Invalid { field, .. } if field == "a"),
            "{e}"
        );
        let e = decode(&r, "p/T", &[1, 0, 0, 0, 2, 0, 0, 0, b'x', b'y']).expect_err("no NUL");
        assert!(
            matches!(&e, DriverError::Invalid { field, .. } if field == "s"),
            "{e}"
        );
        let e = decode(&r, "p/T", &[1, 0, 0, 0, 2, 0, 0, 0, 0xff, 0]).expect_err("bad utf8");
        assert!(
            matches!(&e, DriverError::Invalid { field, .. } if field == "s"),
            "{e}"
        );
        let e = decode_payload(&r, "p/T", &[0, 0, 0, 0, 1]).expect_err("big-endian header");
        assert_eq!(
            e,
            DriverError::Encapsulation {
                found: vec![0, 0, 0, 0]
            }
        );
    }

    #[test]
    fn encode_checks_values_against_the_definition() {
        let v = Value::Struct(vec![
            ("sec".into(), Value::U32(1)),
            ("nanosec".into(), Value::U32(2)),
        ]);
        let e = encode(&reg(), "builtin_interfaces/Time", &v).expect_err("wrong type");
        assert!(
            matches!(&e, DriverError::Encode { field, .. } if field == "sec"),
            "{e}"
        );
        let v = Value::Struct(vec![("sec".into(), Value::I32(1))]);
        let e = encode(&reg(), "builtin_interfaces/Time", &v).expect_err("missing");
        assert!(
            matches!(&e, DriverError::Encode { field, .. } if field == "nanosec"),
            "{e}"
        );
    }
}
