//! ROS 2 `.msg` definitions: a parser and a registry of parsed types.
//!
//! Supported: the primitive types (`bool byte char float32 float64 int8 … uint64 string`,
//! bounded strings `string<=N`), nested types (`pkg/Type`, or `Type` within the same package;
//! `Header` means `std_msgs/Header`), unbounded `T[]`, bounded `T[<=N]` and fixed `T[N]` arrays,
//! constants (`TYPE NAME=VALUE`) and default values (parsed and kept as text). `wstring` parses
//! but the codec refuses it.

use std::collections::BTreeMap;
use std::path::Path;

use crate::DriverError;

/// A primitive ROS 2 type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Primitive {
    Bool,
    /// `byte` and `octet`: one unsigned byte.
    Byte,
    /// `char`: one unsigned byte in ROS 2.
    Char,
    Int8,
    Uint8,
    Int16,
    Uint16,
    Int32,
    Uint32,
    Int64,
    Uint64,
    Float32,
    Float64,
    /// `string` or `string<=N` (the bound is `Some(N)`).
    String(Option<usize>),
    WString(Option<usize>),
}

impl Primitive {
    fn parse(s: &str) -> Option<Primitive> {
        let bounded = |prefix: &str| -> Option<Option<usize>> {
            let rest = s.strip_prefix(prefix)?;
            if rest.is_empty() {
                return Some(None);
            }
            rest.strip_prefix("<=")?.parse().ok().map(Some)
        };
        Some(match s {
            "bool" => Primitive::Bool,
            "byte" | "octet" => Primitive::Byte,
            "char" => Primitive::Char,
            "int8" => Primitive::Int8,
            "uint8" => Primitive::Uint8,
            "int16" => Primitive::Int16,
            "uint16" => Primitive::Uint16,
            "int32" => Primitive::Int32,
            "uint32" => Primitive::Uint32,
            "int64" => Primitive::Int64,
            "uint64" => Primitive::Uint64,
            "float32" => Primitive::Float32,
            "float64" => Primitive::Float64,
            _ => {
                if s.starts_with("wstring") {
                    return bounded("wstring").map(Primitive::WString);
                }
                if s.starts_with("string") {
                    return bounded("string").map(Primitive::String);
                }
                return None;
            }
        })
    }

    /// Size and CDR alignment of a fixed-size primitive; `None` for strings.
    pub fn size(self) -> Option<usize> {
        match self {
            Primitive::Bool
            | Primitive::Byte
            | Primitive::Char
            | Primitive::Int8
            | Primitive::Uint8 => Some(1),
            Primitive::Int16 | Primitive::Uint16 => Some(2),
            Primitive::Int32 | Primitive::Uint32 | Primitive::Float32 => Some(4),
            Primitive::Int64 | Primitive::Uint64 | Primitive::Float64 => Some(8),
            Primitive::String(_) | Primitive::WString(_) => None,
        }
    }
}

/// The element type of a field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseType {
    Primitive(Primitive),
    /// A nested message, fully qualified: `std_msgs/Header`.
    Message(String),
}

/// Whether a field is a single value or an array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArrayKind {
    Single,
    /// `T[]` (`None`) or `T[<=N]` (`Some(N)`): a CDR sequence with a u32 length.
    Sequence(Option<usize>),
    /// `T[N]`: exactly N elements, no length on the wire.
    Fixed(usize),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: String,
    pub base: BaseType,
    pub array: ArrayKind,
    /// The default value as written, if any.
    pub default: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Constant {
    pub name: String,
    pub ty: Primitive,
    /// The value as written.
    pub value: String,
}

/// One parsed `.msg` file.
#[derive(Debug, Clone, PartialEq)]
pub struct MsgDef {
    /// `pkg/Type`.
    pub name: String,
    pub fields: Vec<Field>,
    pub constants: Vec<Constant>,
    /// The file's text, as read (for MCAP `ros2msg` schemas).
    pub text: String,
}

impl MsgDef {
    pub fn package(&self) -> &str {
        self.name.split_once('/').map(|(p, _)| p).unwrap_or("")
    }
    /// The DDS type name rmw uses: `pkg::msg::dds_::Type_`.
    pub fn dds_type_name(&self) -> String {
        let (p, t) = self
            .name
            .split_once('/')
            .unwrap_or(("", self.name.as_str()));
        format!("{p}::msg::dds_::{t}_")
    }
}

fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_alphabetic())
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
}

/// Parse one `.msg` file. `name` is `pkg/Type`; `file` is only used in error messages.
pub fn parse_msg(name: &str, text: &str, file: &str) -> Result<MsgDef, DriverError> {
    let err = |line: usize, what: String| DriverError::MsgParse {
        file: file.to_string(),
        line,
        what,
    };
    let Some((package, type_name)) = name.split_once('/') else {
        return Err(err(0, format!("type name '{name}' is not pkg/Type")));
    };
    if !is_ident(package) || !is_ident(type_name) {
        return Err(err(0, format!("type name '{name}' is not pkg/Type")));
    }
    let mut fields: Vec<Field> = Vec::new();
    let mut constants = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (ty, rest) = match line.split_once(|c: char| c.is_whitespace()) {
            Some((t, r)) => (t, r.trim()),
            None => {
                return Err(err(
                    line_no,
                    format!("'{line}' has a type but no field name"),
                ))
            }
        };
        // Constant: NAME=VALUE (spaces allowed around '='); string constants keep '#'.
        if let Some((cname, value)) = rest.split_once('=') {
            let cname = cname.trim();
            if is_ident(cname) && !cname.contains(char::is_whitespace) {
                let prim = Primitive::parse(ty).ok_or_else(|| {
                    err(
                        line_no,
                        format!("constant '{cname}' has non-primitive type '{ty}'"),
                    )
                })?;
                let value = if matches!(prim, Primitive::String(_) | Primitive::WString(_)) {
                    value.trim().to_string()
                } else {
                    strip_comment(value).trim().to_string()
                };
                if value.is_empty() {
                    return Err(err(line_no, format!("constant '{cname}' has no value")));
                }
                constants.push(Constant {
                    name: cname.to_string(),
                    ty: prim,
                    value,
                });
                continue;
            }
        }
        let rest = strip_comment(rest).trim();
        let (fname, default) = match rest.split_once(|c: char| c.is_whitespace()) {
            Some((n, d)) => (n, Some(d.trim().to_string())),
            None => (rest, None),
        };
        if !is_ident(fname) {
            return Err(err(line_no, format!("'{fname}' is not a valid field name")));
        }
        if fields.iter().any(|f| f.name == fname) {
            return Err(err(line_no, format!("field '{fname}' appears twice")));
        }
        let (base_s, array) =
            parse_array(ty).ok_or_else(|| err(line_no, format!("bad array type '{ty}'")))?;
        let base = match Primitive::parse(base_s) {
            Some(p) => BaseType::Primitive(p),
            None => {
                let full = if base_s == "Header" {
                    "std_msgs/Header".to_string()
                } else if base_s.contains('/') {
                    base_s.to_string()
                } else {
                    format!("{package}/{base_s}")
                };
                let ok = full
                    .split_once('/')
                    .is_some_and(|(p, t)| is_ident(p) && is_ident(t));
                if !ok {
                    return Err(err(
                        line_no,
                        format!("'{base_s}' is neither a primitive nor pkg/Type"),
                    ));
                }
                BaseType::Message(full)
            }
        };
        fields.push(Field {
            name: fname.to_string(),
            base,
            array,
            default,
        });
    }
    Ok(MsgDef {
        name: name.to_string(),
        fields,
        constants,
        text: text.to_string(),
    })
}

fn strip_comment(s: &str) -> &str {
    s.split_once('#').map(|(a, _)| a).unwrap_or(s)
}

fn parse_array(ty: &str) -> Option<(&str, ArrayKind)> {
    let Some(open) = ty.find('[') else {
        return Some((ty, ArrayKind::Single));
    };
    let inner = ty[open..].strip_prefix('[')?.strip_suffix(']')?;
    let base = &ty[..open];
    let kind = if inner.is_empty() {
        ArrayKind::Sequence(None)
    } else if let Some(n) = inner.strip_prefix("<=") {
        ArrayKind::Sequence(Some(n.parse().ok()?))
    } else {
        ArrayKind::Fixed(inner.parse().ok()?)
    };
    Some((base, kind))
}

/// Parsed message types by `pkg/Type`.
#[derive(Debug, Clone, Default)]
pub struct MsgRegistry {
    types: BTreeMap<String, MsgDef>,
}

/// The definitions shipped in `drivers/msg/`, embedded at compile time.
const BUILTIN: &[(&str, &str)] = &[
    (
        "builtin_interfaces/Time",
        include_str!("../msg/builtin_interfaces/msg/Time.msg"),
    ),
    (
        "builtin_interfaces/Duration",
        include_str!("../msg/builtin_interfaces/msg/Duration.msg"),
    ),
    (
        "std_msgs/Header",
        include_str!("../msg/std_msgs/msg/Header.msg"),
    ),
    (
        "sensor_msgs/JointState",
        include_str!("../msg/sensor_msgs/msg/JointState.msg"),
    ),
    (
        "baxter_core_msgs/JointCommand",
        include_str!("../msg/baxter_core_msgs/msg/JointCommand.msg"),
    ),
    (
        "teamtree_msgs/Ack",
        include_str!("../msg/teamtree_msgs/msg/Ack.msg"),
    ),
    (
        "teamtree_msgs/Claim",
        include_str!("../msg/teamtree_msgs/msg/Claim.msg"),
    ),
    (
        "teamtree_msgs/SkillChoice",
        include_str!("../msg/teamtree_msgs/msg/SkillChoice.msg"),
    ),
    (
        "teamtree_msgs/Grant",
        include_str!("../msg/teamtree_msgs/msg/Grant.msg"),
    ),
    (
        "teamtree_msgs/PlannedDuration",
        include_str!("../msg/teamtree_msgs/msg/PlannedDuration.msg"),
    ),
    (
        "teamtree_msgs/PeerState",
        include_str!("../msg/teamtree_msgs/msg/PeerState.msg"),
    ),
    (
        "teamtree_msgs/ObjectStatus",
        include_str!("../msg/teamtree_msgs/msg/ObjectStatus.msg"),
    ),
    (
        "teamtree_msgs/DialogueTurn",
        include_str!("../msg/teamtree_msgs/msg/DialogueTurn.msg"),
    ),
    (
        "teamtree_msgs/RunEvent",
        include_str!("../msg/teamtree_msgs/msg/RunEvent.msg"),
    ),
    (
        "geometry_msgs/Point",
        include_str!("../msg/geometry_msgs/msg/Point.msg"),
    ),
    (
        "geometry_msgs/Quaternion",
        include_str!("../msg/geometry_msgs/msg/Quaternion.msg"),
    ),
    (
        "geometry_msgs/Pose",
        include_str!("../msg/geometry_msgs/msg/Pose.msg"),
    ),
    (
        "geometry_msgs/PoseStamped",
        include_str!("../msg/geometry_msgs/msg/PoseStamped.msg"),
    ),
    (
        "geometry_msgs/Vector3",
        include_str!("../msg/geometry_msgs/msg/Vector3.msg"),
    ),
    (
        "geometry_msgs/Transform",
        include_str!("../msg/geometry_msgs/msg/Transform.msg"),
    ),
    (
        "geometry_msgs/TransformStamped",
        include_str!("../msg/geometry_msgs/msg/TransformStamped.msg"),
    ),
    (
        "trajectory_msgs/JointTrajectoryPoint",
        include_str!("../msg/trajectory_msgs/msg/JointTrajectoryPoint.msg"),
    ),
    (
        "trajectory_msgs/JointTrajectory",
        include_str!("../msg/trajectory_msgs/msg/JointTrajectory.msg"),
    ),
    (
        "baxter_core_msgs/AssemblyState",
        include_str!("../msg/baxter_core_msgs/msg/AssemblyState.msg"),
    ),
    (
        "baxter_core_msgs/EndEffectorCommand",
        include_str!("../msg/baxter_core_msgs/msg/EndEffectorCommand.msg"),
    ),
    (
        "baxter_core_msgs/EndEffectorState",
        include_str!("../msg/baxter_core_msgs/msg/EndEffectorState.msg"),
    ),
    (
        "sensor_msgs/Image",
        include_str!("../msg/sensor_msgs/msg/Image.msg"),
    ),
    (
        "sensor_msgs/RegionOfInterest",
        include_str!("../msg/sensor_msgs/msg/RegionOfInterest.msg"),
    ),
    (
        "sensor_msgs/CameraInfo",
        include_str!("../msg/sensor_msgs/msg/CameraInfo.msg"),
    ),
    (
        "std_msgs/String",
        include_str!("../msg/std_msgs/msg/String.msg"),
    ),
    (
        "std_msgs/Bool",
        include_str!("../msg/std_msgs/msg/Bool.msg"),
    ),
    (
        "std_msgs/Empty",
        include_str!("../msg/std_msgs/msg/Empty.msg"),
    ),
    (
        "std_msgs/Float64",
        include_str!("../msg/std_msgs/msg/Float64.msg"),
    ),
    (
        "std_msgs/UInt16",
        include_str!("../msg/std_msgs/msg/UInt16.msg"),
    ),
    (
        "sound_play/SoundRequest",
        include_str!("../msg/sound_play/msg/SoundRequest.msg"),
    ),
    (
        "tf2_msgs/TFMessage",
        include_str!("../msg/tf2_msgs/msg/TFMessage.msg"),
    ),
];

impl MsgRegistry {
    pub fn new() -> MsgRegistry {
        MsgRegistry::default()
    }

    /// The types in `drivers/msg/` (std_msgs/Header, builtin_interfaces/Time and Duration,
    /// sensor_msgs/JointState, baxter_core_msgs/JointCommand, teamtree_msgs/*).
    pub fn builtin() -> Result<MsgRegistry, DriverError> {
        let mut r = MsgRegistry::new();
        for (name, text) in BUILTIN {
            r.add(parse_msg(
                name,
                text,
                &format!("msg/{}.msg", name.replace('/', "/msg/")),
            )?);
        }
        r.check()?;
        Ok(r)
    }

    /// Add every `PKG/msg/TYPE.msg` below `root` (a folder laid out like `drivers/msg/`).
    pub fn load_dir(&mut self, root: &Path) -> Result<usize, DriverError> {
        let io = |p: &Path, e: std::io::Error| DriverError::MsgParse {
            file: p.display().to_string(),
            line: 0,
            what: e.to_string(),
        };
        let mut n = 0;
        let mut pkgs: Vec<_> = std::fs::read_dir(root)
            .map_err(|e| io(root, e))?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .collect();
        pkgs.sort();
        for pkg in pkgs {
            let msg_dir = pkg.join("msg");
            let Some(pkg_name) = pkg.file_name().and_then(|s| s.to_str()) else {
                continue;
            };
            if !msg_dir.is_dir() {
                continue;
            }
            let mut files: Vec<_> = std::fs::read_dir(&msg_dir)
                .map_err(|e| io(&msg_dir, e))?
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .collect();
            files.sort();
            for f in files {
                if f.extension().and_then(|e| e.to_str()) != Some("msg") {
                    continue;
                }
                let Some(stem) = f.file_stem().and_then(|s| s.to_str()) else {
                    continue;
                };
                let text = std::fs::read_to_string(&f).map_err(|e| io(&f, e))?;
                self.add(parse_msg(
                    &format!("{pkg_name}/{stem}"),
                    &text,
                    &f.display().to_string(),
                )?);
                n += 1;
            }
        }
        self.check()?;
        Ok(n)
    }

    pub fn add(&mut self, def: MsgDef) {
        self.types.insert(def.name.clone(), def);
    }

    pub fn get(&self, name: &str) -> Option<&MsgDef> {
        self.types.get(name)
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.types.keys().map(|s| s.as_str())
    }

    /// Every referenced type is known and no type contains itself.
    pub fn check(&self) -> Result<(), DriverError> {
        for name in self.types.keys() {
            self.check_one(name, &mut Vec::new())?;
        }
        Ok(())
    }

    fn check_one(&self, name: &str, stack: &mut Vec<String>) -> Result<(), DriverError> {
        if stack.iter().any(|s| s == name) {
            return Err(DriverError::RecursiveType {
                name: name.to_string(),
            });
        }
        let used_by = stack.last().cloned().unwrap_or_else(|| "<root>".into());
        let def = self.get(name).ok_or_else(|| DriverError::UnknownType {
            name: name.to_string(),
            used_by,
        })?;
        stack.push(name.to_string());
        for f in &def.fields {
            if let BaseType::Message(m) = &f.base {
                self.check_one(m, stack)?;
            }
        }
        stack.pop();
        Ok(())
    }

    /// The MCAP `ros2msg` schema text: the definition, then every nested type once, each after
    /// a line of 80 `=` and `MSG: pkg/Type`.
    pub fn schema_text(&self, name: &str) -> Result<String, DriverError> {
        let def = self.get(name).ok_or_else(|| DriverError::UnknownType {
            name: name.to_string(),
            used_by: "<schema>".into(),
        })?;
        let mut out = def.text.trim_end().to_string();
        out.push('\n');
        let mut seen = vec![name.to_string()];
        let mut queue: Vec<String> = nested(def);
        while let Some(n) = queue.first().cloned() {
            queue.remove(0);
            if seen.contains(&n) {
                continue;
            }
            let d = self.get(&n).ok_or_else(|| DriverError::UnknownType {
                name: n.clone(),
                used_by: name.to_string(),
            })?;
            out.push_str(&"=".repeat(80));
            out.push_str(&format!("\nMSG: {n}\n"));
            out.push_str(d.text.trim_end());
            out.push('\n');
            queue.extend(nested(d));
            seen.push(n);
        }
        Ok(out)
    }
}

fn nested(d: &MsgDef) -> Vec<String> {
    d.fields
        .iter()
        .filter_map(|f| match &f.base {
            BaseType::Message(m) => Some(m.clone()),
            BaseType::Primitive(_) => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_joint_command_with_constants() {
        let r = MsgRegistry::builtin().expect("builtin definitions parse");
        let jc = r
            .get("baxter_core_msgs/JointCommand")
            .expect("JointCommand is built in");
        let names: Vec<_> = jc.fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["mode", "command", "names"]);
        assert_eq!(jc.fields[1].base, BaseType::Primitive(Primitive::Float64));
        assert_eq!(jc.fields[1].array, ArrayKind::Sequence(None));
        assert_eq!(jc.constants.len(), 4);
        assert_eq!(jc.constants[0].name, "POSITION_MODE");
        assert_eq!(jc.constants[0].value, "1");
        assert_eq!(
            jc.dds_type_name(),
            "baxter_core_msgs::msg::dds_::JointCommand_"
        );
    }

    #[test]
    fn resolves_nested_and_bounded_types() {
        let r = MsgRegistry::builtin().expect("builtin definitions parse");
        let js = r.get("sensor_msgs/JointState").expect("JointState");
        assert_eq!(
            js.fields[0].base,
            BaseType::Message("std_msgs/Header".into())
        );
        let ps = r.get("teamtree_msgs/PeerState").expect("PeerState");
        let claim = ps
            .fields
            .iter()
            .find(|f| f.name == "claim")
            .expect("claim field");
        assert_eq!(claim.base, BaseType::Message("teamtree_msgs/Claim".into()));
        assert_eq!(claim.array, ArrayKind::Sequence(Some(1)));
        assert_eq!(
            ps.constants
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>(),
            ["KIND_ROBOT", "KIND_HUMAN", "KIND_WITNESS"]
        );
    }

    #[test]
    fn parse_errors_name_file_and_line() {
        let e = parse_msg("p/T", "int32 a\n\nfloat64[x] b\n", "T.msg").expect_err("bad array");
        assert_eq!(
            e,
            DriverError::MsgParse {
                file: "T.msg".into(),
                line: 3,
                what: "bad array type 'float64[x]'".into()
            }
        );
        let e = parse_msg("p/T", "int32 a\nint32 a\n", "T.msg").expect_err("duplicate");
        assert!(matches!(e, DriverError::MsgParse { line: 2, .. }), "{e}");
        let e = parse_msg("p/T", "int32\n", "T.msg").expect_err("no name");
        assert!(matches!(e, DriverError::MsgParse { line: 1, .. }), "{e}");
    }

    #[test]
    fn defaults_comments_and_string_constants() {
        let d = parse_msg(
            "p/T",
            "string S=\"a # b\"\nint32 x 5 # five\nstring<=8 y\nfloat32[3] z\n",
            "T.msg",
        )
        .expect("parses");
        assert_eq!(d.constants[0].value, "\"a # b\"");
        assert_eq!(d.fields[0].default.as_deref(), Some("5"));
        assert_eq!(
            d.fields[1].base,
            BaseType::Primitive(Primitive::String(Some(8)))
        );
        assert_eq!(d.fields[2].array, ArrayKind::Fixed(3));
    }

    #[test]
    fn unknown_nested_type_is_reported() {
        let mut r = MsgRegistry::new();
        r.add(parse_msg("p/A", "p/B b\n", "A.msg").expect("parses"));
        assert_eq!(
            r.check(),
            Err(DriverError::UnknownType {
                name: "p/B".into(),
                used_by: "p/A".into()
            })
        );
    }

    #[test]
    fn schema_text_lists_nested_types_once() {
        let r = MsgRegistry::builtin().expect("builtin");
        let s = r.schema_text("sensor_msgs/JointState").expect("schema");
        assert_eq!(s.matches("MSG: std_msgs/Header").count(), 1);
        assert_eq!(s.matches("MSG: builtin_interfaces/Time").count(), 1);
        assert!(s.contains(&format!("{}\nMSG: std_msgs/Header\n", "=".repeat(80))));
    }

    #[test]
    fn load_dir_reads_the_shipped_folder() {
        let mut r = MsgRegistry::new();
        let n = r
            .load_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("msg"))
            .expect("load msg/");
        assert_eq!(n, BUILTIN.len());
        assert!(r.get("teamtree_msgs/PeerState").is_some());
    }
}
