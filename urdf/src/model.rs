use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use teamtree_hal::JointLimit;

use crate::UrdfError;

/// The joint types of the URDF specification.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Fixed,
    Revolute,
    Continuous,
    Prismatic,
    Floating,
    Planar,
}

impl JointKind {
    fn parse(s: &str) -> Option<JointKind> {
        Some(match s {
            "fixed" => JointKind::Fixed,
            "revolute" => JointKind::Revolute,
            "continuous" => JointKind::Continuous,
            "prismatic" => JointKind::Prismatic,
            "floating" => JointKind::Floating,
            "planar" => JointKind::Planar,
            _ => return None,
        })
    }

    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Fixed => "fixed",
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Floating => "floating",
            JointKind::Planar => "planar",
        }
    }

    /// Revolute, continuous or prismatic: one degree of freedom.
    pub fn is_single_dof(self) -> bool {
        matches!(
            self,
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic
        )
    }
}

/// One validated joint of a robot model.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    pub parent: String,
    pub child: String,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame (meaningful for single-DoF joints).
    pub axis: Unit<Vector3<f64>>,
    /// Limits of single-DoF joints. Continuous joints get infinite position limits; a velocity
    /// of 0 means the URDF gives none (allowed for continuous joints only).
    pub limit: Option<JointLimit>,
    /// Line of the `<joint>` element in the source XML.
    pub line: u32,
}

impl Joint {
    /// The child link's pose in the parent link at joint position `q` (rad or m): the origin,
    /// then the motion about or along the axis (none for fixed and multi-DoF joints).
    pub fn transform(&self, q: f64) -> Isometry3<f64> {
        let motion = match self.kind {
            JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
            JointKind::Fixed | JointKind::Floating | JointKind::Planar => Isometry3::identity(),
        };
        self.origin * motion
    }
}

/// How a chain segment moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    Revolute,
    Continuous,
    Prismatic,
}

/// One movable joint of a serial chain, with every fixed joint before it folded into `origin`.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub joint: String,
    pub motion: Motion,
    /// Pose of this joint's frame in the frame of the previous segment's child link (or of the
    /// chain's base link for the first segment).
    pub origin: Isometry3<f64>,
    pub axis: Unit<Vector3<f64>>,
    pub limit: JointLimit,
}

/// A serial chain from a base link to a tip link (an end effector).
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The tip link's name, used as the chain's name ("left_gripper").
    pub name: String,
    pub base_link: String,
    pub tip_link: String,
    pub segments: Vec<Segment>,
    /// Fixed transform from the last segment's child link to the tip link.
    pub tip_offset: Isometry3<f64>,
}

impl Chain {
    pub fn dof(&self) -> usize {
        self.segments.len()
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.segments.iter().map(|s| s.joint.clone()).collect()
    }

    pub fn limits(&self) -> Vec<JointLimit> {
        self.segments.iter().map(|s| s.limit.clone()).collect()
    }
}

/// A validated robot description: every joint's parent and child exist, the links form one
/// tree, limits are ordered and velocities positive.
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    links: Vec<String>,
    joints: Vec<Joint>,
    root: String,
    /// For each child link, the index of its parent joint.
    parent_joint: HashMap<String, usize>,
    urdf: urdf_rs::Robot,
}

struct JointXml {
    line: u32,
    kind: JointKind,
    has_limit: bool,
}

fn pos_line(doc: &roxmltree::Document, node: &roxmltree::Node) -> u32 {
    doc.text_pos_at(node.range().start).row
}

/// Checks what urdf-rs reports only as a bare string, so that errors can name the element and
/// line: well-formed XML, a `<robot>` root, names, known joint types, parent/child/limit.
fn prescan(xml: &str) -> Result<HashMap<String, JointXml>, UrdfError> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| UrdfError::Xml {
        line: e.pos().row,
        column: e.pos().col,
        message: e.to_string(),
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(UrdfError::NotARobot {
            found: root.tag_name().name().to_string(),
        });
    }
    let mut joints = HashMap::new();
    for node in root.children().filter(|n| n.is_element()) {
        let tag = node.tag_name().name();
        if tag != "link" && tag != "joint" {
            continue;
        }
        let line = pos_line(&doc, &node);
        let name = node
            .attribute("name")
            .ok_or_else(|| UrdfError::MissingAttribute {
                element: tag.to_string(),
                line,
                attribute: "name".into(),
            })?;
        if tag == "link" {
            continue;
        }
        let type_str = node
            .attribute("type")
            .ok_or_else(|| UrdfError::MissingAttribute {
                element: format!("joint name=\"{name}\""),
                line,
                attribute: "type".into(),
            })?;
        let kind = JointKind::parse(type_str).ok_or_else(|| UrdfError::UnknownJointType {
            joint: name.to_string(),
            line,
            kind: type_str.to_string(),
        })?;
        for element in ["parent", "child"] {
            let link = node
                .children()
                .find(|c| c.is_element() && c.tag_name().name() == element)
                .and_then(|c| c.attribute("link"));
            if link.is_none() {
                return Err(UrdfError::MissingElement {
                    joint: name.to_string(),
                    line,
                    element: format!("{element} link=\"...\""),
                });
            }
        }
        let has_limit = node.children().any(|c| {
            c.is_element() && c.tag_name().name() == "limit" && c.attribute("velocity").is_some()
        });
        if matches!(kind, JointKind::Revolute | JointKind::Prismatic) && !has_limit {
            return Err(UrdfError::MissingLimit {
                joint: name.to_string(),
                line,
                kind: type_str.to_string(),
            });
        }
        if joints
            .insert(
                name.to_string(),
                JointXml {
                    line,
                    kind,
                    has_limit,
                },
            )
            .is_some()
        {
            return Err(UrdfError::Duplicate {
                what: "joint",
                name: name.to_string(),
            });
        }
    }
    Ok(joints)
}

fn pose_to_isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = *pose.xyz;
    let [r, p, yaw] = *pose.rpy;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

fn finite(joint: &str, what: &'static str, value: f64) -> Result<f64, UrdfError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(UrdfError::NonFinite {
            joint: joint.to_string(),
            what,
            value,
        })
    }
}

impl RobotModel {
    /// Parses and validates a URDF document.
    pub fn from_urdf_str(xml: &str) -> Result<RobotModel, UrdfError> {
        let xml_joints = prescan(xml)?;
        let urdf = urdf_rs::read_from_string(xml).map_err(|e| UrdfError::Parse {
            message: e.to_string(),
        })?;
        RobotModel::from_parsed(urdf, &xml_joints)
    }

    /// Reads, parses and validates a URDF file; errors name the file.
    pub fn from_urdf_file(path: &Path) -> Result<RobotModel, UrdfError> {
        let xml = std::fs::read_to_string(path).map_err(|e| UrdfError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        RobotModel::from_urdf_str(&xml).map_err(|e| UrdfError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }

    fn from_parsed(
        urdf: urdf_rs::Robot,
        xml_joints: &HashMap<String, JointXml>,
    ) -> Result<RobotModel, UrdfError> {
        let mut link_set = HashSet::new();
        let mut links = Vec::new();
        for l in &urdf.links {
            if !link_set.insert(l.name.clone()) {
                return Err(UrdfError::Duplicate {
                    what: "link",
                    name: l.name.clone(),
                });
            }
            links.push(l.name.clone());
        }
        if links.is_empty() {
            return Err(UrdfError::Empty {
                robot: urdf.name.clone(),
            });
        }
        let mut joints = Vec::with_capacity(urdf.joints.len());
        let mut parent_joint: HashMap<String, usize> = HashMap::new();
        for j in &urdf.joints {
            let meta = xml_joints.get(&j.name).ok_or_else(|| UrdfError::Parse {
                message: format!("joint '{}' was parsed but not found in the XML", j.name),
            })?;
            for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !link_set.contains(link) {
                    return Err(UrdfError::MissingLink {
                        joint: j.name.clone(),
                        role,
                        link: link.clone(),
                    });
                }
            }
            if let Some(&first) = parent_joint.get(&j.child.link) {
                let first: &Joint = &joints[first];
                return Err(UrdfError::MultipleParents {
                    link: j.child.link.clone(),
                    first: first.name.clone(),
                    second: j.name.clone(),
                });
            }
            let kind = meta.kind;
            for (what, v) in j.origin.xyz.iter().chain(j.origin.rpy.iter()).enumerate() {
                finite(
                    &j.name,
                    if what < 3 { "origin xyz" } else { "origin rpy" },
                    *v,
                )?;
            }
            let axis = if kind.is_single_dof() {
                let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                for v in a.iter() {
                    finite(&j.name, "axis", *v)?;
                }
                Unit::try_new(a, 1e-9).ok_or_else(|| UrdfError::ZeroAxis {
                    joint: j.name.clone(),
                })?
            } else {
                Vector3::x_axis()
            };
            let limit = match kind {
                JointKind::Revolute | JointKind::Prismatic => {
                    let l = &j.limit;
                    let lower = finite(&j.name, "lower limit", l.lower)?;
                    let upper = finite(&j.name, "upper limit", l.upper)?;
                    if lower > upper {
                        return Err(UrdfError::InvertedLimits {
                            joint: j.name.clone(),
                            lower,
                            upper,
                        });
                    }
                    if !(l.velocity > 0.0 && l.velocity.is_finite()) {
                        return Err(UrdfError::BadVelocity {
                            joint: j.name.clone(),
                            velocity: l.velocity,
                        });
                    }
                    Some(JointLimit {
                        name: j.name.clone(),
                        lower,
                        upper,
                        velocity: l.velocity,
                        effort: l.effort.max(0.0),
                    })
                }
                JointKind::Continuous => {
                    let velocity = if meta.has_limit {
                        j.limit.velocity
                    } else {
                        0.0
                    };
                    if !(velocity >= 0.0 && velocity.is_finite()) {
                        return Err(UrdfError::BadVelocity {
                            joint: j.name.clone(),
                            velocity,
                        });
                    }
                    Some(JointLimit {
                        name: j.name.clone(),
                        lower: f64::NEG_INFINITY,
                        upper: f64::INFINITY,
                        velocity,
                        effort: if meta.has_limit {
                            j.limit.effort.max(0.0)
                        } else {
                            0.0
                        },
                    })
                }
                _ => None,
            };
            parent_joint.insert(j.child.link.clone(), joints.len());
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: pose_to_isometry(&j.origin),
                axis,
                limit,
                line: meta.line,
            });
        }
        // One tree: exactly one link without a parent, and every link reachable from it.
        let roots: Vec<String> = links
            .iter()
            .filter(|l| !parent_joint.contains_key(*l))
            .cloned()
            .collect();
        let mut children: HashMap<&str, Vec<&str>> = HashMap::new();
        for j in &joints {
            children
                .entry(j.parent.as_str())
                .or_default()
                .push(j.child.as_str());
        }
        let mut seen: HashSet<&str> = HashSet::new();
        let mut stack: Vec<&str> = roots.iter().map(String::as_str).collect();
        while let Some(l) = stack.pop() {
            if seen.insert(l) {
                stack.extend(children.get(l).into_iter().flatten());
            }
        }
        if seen.len() < links.len() {
            let joints = joints
                .iter()
                .filter(|j| !seen.contains(j.child.as_str()))
                .map(|j| j.name.clone())
                .collect();
            return Err(UrdfError::Cycle { joints });
        }
        if roots.len() > 1 {
            return Err(UrdfError::MultipleRoots { roots });
        }
        let root = roots.into_iter().next().ok_or_else(|| UrdfError::Empty {
            robot: urdf.name.clone(),
        })?;
        Ok(RobotModel {
            name: urdf.name.clone(),
            links,
            joints,
            root,
            parent_joint,
            urdf,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// The link with no parent.
    pub fn root_link(&self) -> &str {
        &self.root
    }

    pub fn links(&self) -> &[String] {
        &self.links
    }

    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    pub fn joint(&self, name: &str) -> Option<&Joint> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// Limits of every single-DoF joint, in document order.
    pub fn joint_limits(&self) -> Vec<JointLimit> {
        self.joints.iter().filter_map(|j| j.limit.clone()).collect()
    }

    /// The parsed URDF as urdf-rs gives it (geometry, inertia, materials).
    pub fn urdf(&self) -> &urdf_rs::Robot {
        &self.urdf
    }

    fn check_link(&self, link: &str) -> Result<(), UrdfError> {
        if self.links.iter().any(|l| l == link) {
            Ok(())
        } else {
            Err(UrdfError::UnknownLink {
                link: link.to_string(),
                robot: self.name.clone(),
            })
        }
    }

    /// Joints from `base` down to `tip`, in order from the base.
    fn path(&self, base: &str, tip: &str) -> Result<Vec<&Joint>, UrdfError> {
        self.check_link(base)?;
        self.check_link(tip)?;
        let mut path = Vec::new();
        let mut link = tip;
        while link != base {
            match self.parent_joint.get(link) {
                Some(&j) => {
                    let joint = &self.joints[j];
                    path.push(joint);
                    link = &joint.parent;
                }
                None => {
                    return Err(UrdfError::NotAChain {
                        base: base.to_string(),
                        tip: tip.to_string(),
                    })
                }
            }
        }
        path.reverse();
        Ok(path)
    }

    /// The serial chain from `base` to `tip`, fixed joints folded into the segments.
    pub fn chain(&self, base: &str, tip: &str) -> Result<Chain, UrdfError> {
        let mut segments = Vec::new();
        let mut pending = Isometry3::identity();
        for j in self.path(base, tip)? {
            match j.kind {
                JointKind::Fixed => pending *= j.origin,
                JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
                    let motion = match j.kind {
                        JointKind::Revolute => Motion::Revolute,
                        JointKind::Continuous => Motion::Continuous,
                        _ => Motion::Prismatic,
                    };
                    let limit = j.limit.clone().ok_or_else(|| UrdfError::MissingLimit {
                        joint: j.name.clone(),
                        line: j.line,
                        kind: j.kind.as_str().to_string(),
                    })?;
                    segments.push(Segment {
                        joint: j.name.clone(),
                        motion,
                        origin: pending * j.origin,
                        axis: j.axis,
                        limit,
                    });
                    pending = Isometry3::identity();
                }
                JointKind::Floating | JointKind::Planar => {
                    return Err(UrdfError::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: j.kind.as_str().to_string(),
                    })
                }
            }
        }
        Ok(Chain {
            name: tip.to_string(),
            base_link: base.to_string(),
            tip_link: tip.to_string(),
            segments,
            tip_offset: pending,
        })
    }

    /// The arms of the robot: for every leaf link, the chain from the root; leaves that share
    /// their last movable joint keep only the deepest one (the gripper rather than the wrist
    /// camera); chains whose movable joints are all part of a longer chain (a link on the
    /// forearm) and chains with fewer than `min_dof` movable joints are dropped. Sorted by name.
    pub fn end_effector_chains(&self, min_dof: usize) -> Vec<Chain> {
        let parents: HashSet<&str> = self.joints.iter().map(|j| j.parent.as_str()).collect();
        // last movable joint -> (depth, tip name, chain)
        let mut best: HashMap<String, (usize, Chain)> = HashMap::new();
        for leaf in self.links.iter().filter(|l| !parents.contains(l.as_str())) {
            let Ok(path) = self.path(&self.root, leaf) else {
                continue;
            };
            let Ok(chain) = self.chain(&self.root, leaf) else {
                continue;
            };
            let Some(last) = chain.segments.last().map(|s| s.joint.clone()) else {
                continue;
            };
            let depth = path.len();
            match best.get(&last) {
                Some((d, c)) if *d > depth || (*d == depth && c.name <= chain.name) => {}
                _ => {
                    best.insert(last, (depth, chain));
                }
            }
        }
        let chains: Vec<Chain> = best.into_values().map(|(_, c)| c).collect();
        let mut out: Vec<Chain> = chains
            .iter()
            .filter(|c| c.dof() >= min_dof)
            .filter(|c| {
                let mine: HashSet<&str> = c.segments.iter().map(|s| s.joint.as_str()).collect();
                !chains.iter().any(|o| {
                    o.dof() > c.dof()
                        && mine
                            .iter()
                            .all(|j| o.segments.iter().any(|s| s.joint == *j))
                })
            })
            .cloned()
            .collect();
        out.sort_by(|a, b| a.name.cmp(&b.name));
        out
    }

    /// The end-effector chain named `name` (its tip link), or a chain from the root to the link
    /// `name` when no end-effector chain has that name.
    pub fn arm(&self, name: &str) -> Result<Chain, UrdfError> {
        if let Some(c) = self
            .end_effector_chains(1)
            .into_iter()
            .find(|c| c.name == name)
        {
            return Ok(c);
        }
        if self.links.iter().any(|l| l == name) {
            return self.chain(&self.root, name);
        }
        Err(UrdfError::UnknownChain {
            robot: self.name.clone(),
            name: name.to_string(),
            available: self
                .end_effector_chains(1)
                .into_iter()
                .map(|c| c.name)
                .collect(),
        })
    }
}
