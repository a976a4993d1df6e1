use std::path::PathBuf;

/// Everything that can be wrong with a robot description, naming the element (joint or link),
/// the line where the XML gives one, and the bad value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfError {
    #[error("cannot read URDF file '{path}': {reason}")]
    Io { path: PathBuf, reason: String },
    #[error("malformed XML at line {line}, column {column}: {message}")]
    Xml {
        line: u32,
        column: u32,
        message: String,
    },
    #[error("the root element is <{found}>, expected <robot>")]
    NotARobot { found: String },
    #[error("<{element}> at line {line} has no '{attribute}' attribute")]
    MissingAttribute {
        element: String,
        line: u32,
        attribute: String,
    },
    #[error(
        "joint '{joint}' (line {line}) has unknown type '{kind}' \
         (expected revolute, continuous, prismatic, fixed, floating or planar)"
    )]
    UnknownJointType {
        joint: String,
        line: u32,
        kind: String,
    },
    #[error("joint '{joint}' (line {line}) has no <{element}> element")]
    MissingElement {
        joint: String,
        line: u32,
        element: String,
    },
    #[error("joint '{joint}' (line {line}) of type {kind} needs a <limit> with a velocity")]
    MissingLimit {
        joint: String,
        line: u32,
        kind: String,
    },
    #[error("the URDF could not be parsed: {message}")]
    Parse { message: String },
    #[error("{what} '{name}' is defined more than once")]
    Duplicate { what: &'static str, name: String },
    #[error("joint '{joint}' names {role} link '{link}', which is not defined")]
    MissingLink {
        joint: String,
        role: &'static str,
        link: String,
    },
    #[error("link '{link}' has two parent joints, '{first}' and '{second}'")]
    MultipleParents {
        link: String,
        first: String,
        second: String,
    },
    #[error("joints {joints:?} form a cycle")]
    Cycle { joints: Vec<String> },
    #[error("the robot has several root links {roots:?}; a URDF must be one tree")]
    MultipleRoots { roots: Vec<String> },
    #[error("robot '{robot}' has no links")]
    Empty { robot: String },
    #[error("joint '{joint}': lower limit {lower} is above upper limit {upper}")]
    InvertedLimits {
        joint: String,
        lower: f64,
        upper: f64,
    },
    #[error("joint '{joint}': velocity limit {velocity} must be positive")]
    BadVelocity { joint: String, velocity: f64 },
    #[error("joint '{joint}': {what} {value} is not a finite number")]
    NonFinite {
        joint: String,
        what: &'static str,
        value: f64,
    },
    #[error("joint '{joint}' has a zero axis")]
    ZeroAxis { joint: String },
    #[error("link '{link}' is not part of robot '{robot}'")]
    UnknownLink { link: String, robot: String },
    #[error("link '{base}' is not an ancestor of link '{tip}', so there is no chain between them")]
    NotAChain { base: String, tip: String },
    #[error("joint '{joint}' of type {kind} cannot be part of a serial chain")]
    UnsupportedJoint { joint: String, kind: String },
    #[error("robot '{robot}' has no chain '{name}'; its chains are {available:?}")]
    UnknownChain {
        robot: String,
        name: String,
        available: Vec<String>,
    },
    #[error("{path}: {source}")]
    InFile {
        path: PathBuf,
        #[source]
        source: Box<UrdfError>,
    },
}

impl UrdfError {
    /// The error without the file it came from.
    pub fn root_cause(&self) -> &UrdfError {
        match self {
            UrdfError::InFile { source, .. } => source.root_cause(),
            other => other,
        }
    }
}
