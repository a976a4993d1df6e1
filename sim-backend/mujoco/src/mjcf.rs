//! MJCF generated in code from a [`SceneSpec`] and a [`RobotModel`]: the robot's links become
//! nested bodies (fixed joints merge, arm joints become hinges with position servos and
//! gravity compensation), collision primitives become geoms, and the scene adds a parallel
//! gripper per arm, the table, the objects, the cameras, the people's hands and the welds that
//! hold a grasped object.
//!
//! Contact groups: robot geoms touch objects and the floor but not each other or the table
//! (contype 2, conaffinity 1); objects touch everything (1, 3); the table touches objects only
//! (4, 1), and with [`SceneSpec::solid_table`] also the finger pads (4, 9; pads 10, 1: a gripper
//! pressed onto the table stops on it, as `teamtree calibrate table --touch` needs); the hand
//! touches nothing (it carries objects through its weld).

use std::collections::{HashMap, HashSet};
use std::fmt::Write;

use teamtree_urdf::nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};
use teamtree_urdf::urdf_rs;
use teamtree_urdf::{JointKind, RobotModel};

use crate::scene::{SceneSpec, Shape};
use crate::MujocoError;

/// Travel of one finger of Baxter's electric gripper (prismatic, 0 to 0.020833 m).
pub const FINGER_TRAVEL: f64 = 0.020833;
/// Half the gap between the finger pads when closed (the wide finger slot: objects 2 to 6 cm
/// across can be grasped).
pub const FINGER_GAP: f64 = 0.01;
/// Half width (across the gap, gripper y), half depth (gripper x) and half length (gripper z)
/// of a finger pad. 7 cm long pads (Baxter's long finger set): with [`FINGER_PAD_Z`] they run
/// from 2 cm behind the gripper frame (5 mm short of the hand's collision cylinder, which
/// ends 2.5 cm behind it) to 5 cm past it, so a grasp 5 cm above the table reaches a
/// 1 cm thin object lying on it.
pub const FINGER_HALF: [f64; 3] = [0.005, 0.012, 0.035];
/// Where a pad's centre sits along the gripper's z (its approach axis, towards the object).
pub const FINGER_PAD_Z: f64 = 0.015;
/// How far behind the gripper frame (along its approach axis) the hand's own collision
/// geometry starts on Baxter (the `<side>_hand` cylinder): an object reaching further up
/// between the fingers than this hits the hand.
pub const PALM_CLEARANCE: f64 = 0.025;
/// Height of the floor below the robot base frame (bottom of the pedestal).
pub const FLOOR_Z: f64 = -0.93;
/// Skin colour of the hand.
pub const SKIN_RGBA: [f64; 4] = [0.87, 0.67, 0.55, 1.0];

/// Names the MJCF uses for the things the twin looks up again.
pub mod names {
    pub fn finger(gripper: &str, side: char) -> String {
        format!("{gripper}_finger_{side}")
    }
    pub fn finger_joint(gripper: &str, side: char) -> String {
        format!("{gripper}_finger_{side}_joint")
    }
    pub fn grip_weld(gripper: &str, object: &str) -> String {
        format!("weld_{gripper}_{object}")
    }
    pub fn hand_weld(slot: usize, object: &str) -> String {
        format!("weld_hand{slot}_{object}")
    }
    pub fn hand(slot: usize) -> String {
        format!("human_hand{slot}")
    }
    pub const TABLE: &str = "table";
    pub fn sheet_texture(sheet: &str) -> String {
        format!("{sheet}_texture")
    }
}

/// One arm to actuate: its joints (in chain order) and the link that carries the gripper.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    pub name: String,
    pub joints: Vec<String>,
    pub gripper_link: String,
}

/// The arms of a robot model: every chain from the root to `tips`, named by the prefix before
/// the first '_' of the tip (Baxter: "left", "right").
pub fn arms_of(model: &RobotModel, tips: &[&str]) -> Result<Vec<ArmSpec>, MujocoError> {
    tips.iter()
        .map(|tip| {
            let chain = model
                .chain(model.root_link(), tip)
                .map_err(|e| MujocoError::Robot {
                    reason: format!("chain to '{tip}': {e}"),
                })?;
            let name = tip.split('_').next().unwrap_or(tip).to_string();
            Ok(ArmSpec {
                name,
                joints: chain.joint_names(),
                gripper_link: tip.to_string(),
            })
        })
        .collect()
}

fn v3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

fn quat(q: &UnitQuaternion<f64>) -> String {
    let c = q.coords; // i j k w
    format!("{} {} {} {}", c[3], c[0], c[1], c[2])
}

fn pose_attrs(iso: &Isometry3<f64>) -> String {
    let t = iso.translation.vector;
    format!(
        "pos=\"{}\" quat=\"{}\"",
        v3([t.x, t.y, t.z]),
        quat(&iso.rotation)
    )
}

fn urdf_pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Vector3::new(p.xyz[0], p.xyz[1], p.xyz[2]).into(),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

/// Baxter's arms are dark grey (its red is in small accent panels): a robot drawn in one dark
/// red would pass, where shaded, as skin to the hand detector.
const ROBOT_GEOM: &str = "contype=\"2\" conaffinity=\"1\" rgba=\"0.22 0.22 0.24 1\"";
const OBJECT_GEOM: &str =
    "contype=\"1\" conaffinity=\"3\" condim=\"4\" friction=\"1 0.01 0.001\" solref=\"0.004 1\"";

struct RobotWriter<'a> {
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    children: HashMap<&'a str, Vec<&'a teamtree_urdf::Joint>>,
    actuated: HashSet<String>,
    grippers: HashMap<String, String>,
    damping: HashMap<&'a str, f64>,
    /// Cameras fixed to a link, by link.
    mounted: HashMap<String, Vec<crate::scene::CameraSpec>>,
    /// The finger pads touch the table.
    solid_table: bool,
}

impl RobotWriter<'_> {
    fn link(&self, out: &mut String, link: &str, depth: usize) -> Result<(), MujocoError> {
        let pad = "  ".repeat(depth);
        let l = self.links.get(link).ok_or_else(|| MujocoError::Robot {
            reason: format!("link '{link}' is referenced by a joint but not defined"),
        })?;
        let i = &l.inertial;
        if i.mass.value > 0.0 {
            // MJCF's fullinertia is in the body frame: rotate the URDF's by its origin.
            let t = &i.inertia;
            let local = Matrix3::new(
                t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
            );
            let r = urdf_pose(&i.origin).rotation.to_rotation_matrix();
            let b = r.matrix() * local * r.matrix().transpose();
            let _ = writeln!(
                out,
                "{pad}<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
                v3([i.origin.xyz[0], i.origin.xyz[1], i.origin.xyz[2]]),
                i.mass.value,
                b[(0, 0)],
                b[(1, 1)],
                b[(2, 2)],
                b[(0, 1)],
                b[(0, 2)],
                b[(1, 2)]
            );
        }
        for (k, c) in l.collision.iter().enumerate() {
            let pose = pose_attrs(&urdf_pose(&c.origin));
            let name = format!("{link}_collision_{k}");
            let shape = match &c.geometry {
                urdf_rs::Geometry::Box { size } => {
                    format!("type=\"box\" size=\"{}\"", v3([size[0] / 2.0, size[1] / 2.0, size[2] / 2.0]))
                }
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    format!("type=\"cylinder\" size=\"{radius} {}\"", length / 2.0)
                }
                urdf_rs::Geometry::Capsule { radius, length } => {
                    format!("type=\"capsule\" size=\"{radius} {}\"", length / 2.0)
                }
                urdf_rs::Geometry::Sphere { radius } => {
                    format!("type=\"sphere\" size=\"{radius}\"")
                }
                urdf_rs::Geometry::Mesh { filename, .. } => {
                    return Err(MujocoError::Robot {
                        reason: format!(
                            "link '{link}' collision {k} is a mesh ('{filename}'); replace it by a primitive"
                        ),
                    })
                }
            };
            let _ = writeln!(
                out,
                "{pad}<geom name=\"{name}\" {shape} {pose} {ROBOT_GEOM}/>"
            );
        }
        if let Some(gripper) = self.grippers.get(link) {
            fingers(out, gripper, &pad, self.solid_table);
        }
        // MuJoCo cameras look along their -z with +y up: x = link x, y = -link y makes the
        // optical frame (z forward, y down) the link's frame.
        for c in self.mounted.get(link).map(Vec::as_slice).unwrap_or(&[]) {
            let _ = writeln!(
                out,
                "{pad}<camera name=\"{}\" pos=\"0 0 0\" xyaxes=\"1 0 0 0 -1 0\" fovy=\"{}\"/>",
                c.name, c.fovy_deg
            );
        }
        for j in self.children.get(link).map(Vec::as_slice).unwrap_or(&[]) {
            let _ = writeln!(
                out,
                "{pad}<body name=\"{}\" {} gravcomp=\"1\">",
                j.child,
                pose_attrs(&j.origin)
            );
            if self.actuated.contains(&j.name) {
                let kind = match j.kind {
                    JointKind::Revolute | JointKind::Continuous => "hinge",
                    JointKind::Prismatic => "slide",
                    other => {
                        return Err(MujocoError::Robot {
                            reason: format!(
                                "arm joint '{}' (line {}) is {}; only single-DoF joints can be actuated",
                                j.name,
                                j.line,
                                other.as_str()
                            ),
                        })
                    }
                };
                let a = j.axis;
                let range = match &j.limit {
                    Some(lim) if lim.lower.is_finite() && lim.upper.is_finite() => {
                        format!("limited=\"true\" range=\"{} {}\"", lim.lower, lim.upper)
                    }
                    _ => "limited=\"false\"".to_string(),
                };
                let damping = self.damping.get(j.name.as_str()).copied().unwrap_or(0.5);
                let _ = writeln!(
                    out,
                    "{pad}  <joint name=\"{}\" type=\"{kind}\" axis=\"{}\" {range} damping=\"{damping}\" armature=\"0.01\"/>",
                    j.name,
                    v3([a.x, a.y, a.z])
                );
            }
            self.link(out, &j.child, depth + 1)?;
            let _ = writeln!(out, "{pad}</body>");
        }
        Ok(())
    }
}

/// The two finger bodies of a parallel gripper, sliding apart along the gripper's y axis;
/// joint 0 = closed, [`FINGER_TRAVEL`] = open. Pads centred [`FINGER_PAD_Z`] past the
/// gripper frame's origin.
fn fingers(out: &mut String, gripper: &str, pad: &str, solid_table: bool) {
    let [hw, hd, hl] = FINGER_HALF;
    let pad_contype = if solid_table { 10 } else { 2 };
    for (side, sign) in [('l', 1.0), ('r', -1.0)] {
        let _ = writeln!(
            out,
            "{pad}<body name=\"{}\" pos=\"0 0 0\" gravcomp=\"1\">\n\
             {pad}  <joint name=\"{}\" type=\"slide\" axis=\"0 {sign} 0\" limited=\"true\" range=\"0 {FINGER_TRAVEL}\" damping=\"2\" armature=\"1\"/>\n\
             {pad}  <inertial pos=\"0 0 0\" mass=\"0.02\" diaginertia=\"1e-5 1e-5 1e-5\"/>\n\
             {pad}  <geom name=\"{}_pad\" type=\"box\" pos=\"0 {} {FINGER_PAD_Z}\" size=\"{hd} {hw} {hl}\" contype=\"{pad_contype}\" conaffinity=\"1\" condim=\"4\" friction=\"1.5 0.02 0.002\" solref=\"0.004 1\" rgba=\"0.15 0.15 0.15 1\"/>\n\
             {pad}</body>",
            names::finger(gripper, side),
            names::finger_joint(gripper, side),
            names::finger(gripper, side),
            sign * (FINGER_GAP + hw),
        );
    }
}

/// Servo gains (N m / rad) for a joint by its position in the chain (shoulder and elbow
/// stiffer than the wrist), critically damped (dampratio 1). At 600 / 150 the gripper trailed
/// a planned pick by 5 mm with the velocity lead (1 cm without), as much as the open fingers'
/// clearance on a 5 cm object; at 1500 / 400 it trails by 3 mm and ends within 0.001 rad.
fn kp_for(index: usize) -> f64 {
    match index {
        0..=3 => 1500.0,
        _ => 400.0,
    }
}

/// The whole world as MJCF.
pub fn generate(
    scene: &SceneSpec,
    robot: &RobotModel,
    arms: &[ArmSpec],
) -> Result<String, MujocoError> {
    scene.validate()?;
    let urdf = robot.urdf();
    let links: HashMap<&str, &urdf_rs::Link> =
        urdf.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut children: HashMap<&str, Vec<&teamtree_urdf::Joint>> = HashMap::new();
    for j in robot.joints() {
        children.entry(j.parent.as_str()).or_default().push(j);
    }
    let damping = urdf
        .joints
        .iter()
        .map(|j| {
            (
                j.name.as_str(),
                j.dynamics.as_ref().map(|d| d.damping).unwrap_or(0.5),
            )
        })
        .collect();
    let mut actuated = HashSet::new();
    for a in arms {
        for j in &a.joints {
            if robot.joint(j).is_none() {
                return Err(MujocoError::Robot {
                    reason: format!("arm '{}' names joint '{j}' that the model lacks", a.name),
                });
            }
            actuated.insert(j.clone());
        }
        if !links.contains_key(a.gripper_link.as_str()) {
            return Err(MujocoError::Robot {
                reason: format!(
                    "arm '{}' gripper link '{}' is not in the model",
                    a.name, a.gripper_link
                ),
            });
        }
    }
    let mut mounted: HashMap<String, Vec<crate::scene::CameraSpec>> = HashMap::new();
    for c in &scene.cameras {
        if let Some(link) = &c.mount {
            if !links.contains_key(link.as_str()) {
                return Err(MujocoError::Robot {
                    reason: format!(
                        "camera '{}' is mounted on link '{link}', which is not in the model",
                        c.name
                    ),
                });
            }
            mounted.entry(link.clone()).or_default().push(c.clone());
        }
    }
    let writer = RobotWriter {
        links,
        children,
        actuated,
        grippers: arms
            .iter()
            .map(|a| (a.gripper_link.clone(), a.name.clone()))
            .collect(),
        damping,
        mounted,
        solid_table: scene.solid_table,
    };

    let mut x = String::new();
    let _ = writeln!(x, "<mujoco model=\"teamtree_{}\">", robot.name());
    let _ = writeln!(
        x,
        "  <compiler angle=\"radian\" inertiafromgeom=\"auto\" balanceinertia=\"true\" boundmass=\"0.001\" boundinertia=\"1e-6\"/>"
    );
    let _ = writeln!(
        x,
        "  <option timestep=\"{}\" integrator=\"implicitfast\" cone=\"elliptic\" impratio=\"5\"/>",
        scene.timestep
    );
    // The offscreen buffer as large as the largest camera: a larger one is cleared (and, with
    // multisampling, resolved) in full every frame.
    let offwidth = scene
        .cameras
        .iter()
        .map(|c| c.width)
        .max()
        .unwrap_or(640)
        .max(1);
    let offheight = scene
        .cameras
        .iter()
        .map(|c| c.height)
        .max()
        .unwrap_or(480)
        .max(1);
    let q = scene.render;
    let _ = writeln!(
        x,
        "  <visual><global offwidth=\"{offwidth}\" offheight=\"{offheight}\"/><quality shadowsize=\"{}\" offsamples=\"{}\"/><map znear=\"0.02\" zfar=\"20\"/></visual>",
        q.shadow_size, q.offscreen_samples
    );
    sheet_assets(&mut x, scene);
    let _ = writeln!(x, "  <worldbody>");
    let _ = writeln!(x, "    <light name=\"top\" pos=\"0.5 0 2.5\" dir=\"0 0 -1\" diffuse=\"0.8 0.8 0.8\" ambient=\"0.3 0.3 0.3\"/>");
    let _ = writeln!(
        x,
        "    <geom name=\"floor\" type=\"plane\" pos=\"0 0 {FLOOR_Z}\" size=\"5 5 0.1\" rgba=\"0.5 0.5 0.5 1\" contype=\"1\" conaffinity=\"1\"/>"
    );
    // Robot, fixed to the world at its root link.
    let _ = writeln!(x, "    <body name=\"{}\" pos=\"0 0 0\">", robot.root_link());
    writer.link(&mut x, robot.root_link(), 3)?;
    let _ = writeln!(x, "    </body>");

    // Table: top (its upper face is the table frame's origin) and four legs.
    let t = &scene.table;
    let _ = writeln!(
        x,
        "    <body name=\"{}\" pos=\"{}\" euler=\"0 0 {}\">",
        names::TABLE,
        v3(t.top_center),
        t.yaw
    );
    let _ = writeln!(
        x,
        "      <geom name=\"table_top\" type=\"box\" pos=\"0 0 {}\" size=\"{} {} {}\" rgba=\"0.6 0.45 0.3 1\" contype=\"4\" conaffinity=\"{}\" condim=\"4\"/>",
        -t.thickness / 2.0,
        t.size[0] / 2.0,
        t.size[1] / 2.0,
        t.thickness / 2.0,
        if scene.solid_table { 9 } else { 1 }
    );
    let leg_h = (t.top_center[2] - t.thickness - FLOOR_Z).max(0.0);
    if leg_h > 0.0 {
        for (k, (sx, sy)) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
            .into_iter()
            .enumerate()
        {
            let _ = writeln!(
                x,
                "      <geom name=\"table_leg_{k}\" type=\"box\" pos=\"{} {} {}\" size=\"0.025 0.025 {}\" rgba=\"0.4 0.3 0.2 1\" contype=\"4\" conaffinity=\"1\"/>",
                sx * (t.size[0] / 2.0 - 0.05),
                sy * (t.size[1] / 2.0 - 0.05),
                -t.thickness - leg_h / 2.0,
                leg_h / 2.0
            );
        }
    }
    let _ = writeln!(x, "    </body>");

    sheets(&mut x, scene);
    for o in &scene.objects {
        let base = scene.table_to_world(o.position);
        let centre = [base[0], base[1], base[2] + o.shape.height() / 2.0];
        let shape = match o.shape {
            Shape::Box { size } => format!(
                "type=\"box\" size=\"{}\"",
                v3([size[0] / 2.0, size[1] / 2.0, size[2] / 2.0])
            ),
            Shape::Cylinder { radius, height } => {
                format!("type=\"cylinder\" size=\"{radius} {}\"", height / 2.0)
            }
        };
        let _ = writeln!(
            x,
            "    <body name=\"{}\" pos=\"{}\" euler=\"0 0 {}\">\n      <freejoint name=\"{}_free\"/>\n      <geom name=\"{}_geom\" {shape} mass=\"{}\" rgba=\"{} {} {} {}\" {OBJECT_GEOM}/>\n    </body>",
            o.name,
            v3(centre),
            t.yaw + o.yaw,
            o.name,
            o.name,
            o.mass,
            o.rgba[0],
            o.rgba[1],
            o.rgba[2],
            o.rgba[3]
        );
    }

    let h = &scene.hands;
    for slot in 0..h.slots {
        let _ = writeln!(
            x,
            "    <body name=\"{}\" mocap=\"true\" pos=\"{}\">\n      <geom name=\"{}_palm\" type=\"box\" size=\"{}\" rgba=\"{} {} {} 1\" contype=\"0\" conaffinity=\"0\"/>\n      <geom name=\"{}_fingers\" type=\"capsule\" fromto=\"{} 0 0 {} 0 0\" size=\"{}\" rgba=\"{} {} {} 1\" contype=\"0\" conaffinity=\"0\"/>\n    </body>",
            names::hand(slot),
            v3(hand_parking(slot)),
            names::hand(slot),
            v3(h.half_size),
            SKIN_RGBA[0],
            SKIN_RGBA[1],
            SKIN_RGBA[2],
            names::hand(slot),
            h.half_size[0],
            h.half_size[0] * 2.0,
            h.half_size[2],
            SKIN_RGBA[0],
            SKIN_RGBA[1],
            SKIN_RGBA[2],
        );
    }

    for c in scene.cameras.iter().filter(|c| c.mount.is_none()) {
        let _ = writeln!(
            x,
            "    <camera name=\"{}\" pos=\"{}\" xyaxes=\"{}\" fovy=\"{}\"/>",
            c.name,
            v3(c.position),
            camera_xyaxes(c.position, c.look_at),
            c.fovy_deg
        );
    }
    let _ = writeln!(x, "  </worldbody>");

    // Welds that hold a grasped or carried object; all off until a grasp engages one.
    let _ = writeln!(x, "  <equality>");
    for o in &scene.objects {
        for a in arms {
            let _ = writeln!(
                x,
                "    <weld name=\"{}\" body1=\"{}\" body2=\"{}\" active=\"false\" solref=\"0.01 1\"/>",
                names::grip_weld(&a.name, &o.name),
                a.gripper_link,
                o.name
            );
        }
        for slot in 0..scene.hands.slots {
            let _ = writeln!(
                x,
                "    <weld name=\"{}\" body1=\"{}\" body2=\"{}\" active=\"false\" solref=\"0.01 1\"/>",
                names::hand_weld(slot, &o.name),
                names::hand(slot),
                o.name
            );
        }
    }
    let _ = writeln!(x, "  </equality>");

    let _ = writeln!(x, "  <actuator>");
    for a in arms {
        for (k, j) in a.joints.iter().enumerate() {
            let range = robot
                .joint(j)
                .and_then(|jj| jj.limit.as_ref())
                .filter(|l| l.lower.is_finite() && l.upper.is_finite())
                .map(|l| format!("ctrlrange=\"{} {}\"", l.lower, l.upper))
                .unwrap_or_else(|| "ctrllimited=\"false\"".into());
            let _ = writeln!(
                x,
                "    <position name=\"{j}\" joint=\"{j}\" kp=\"{}\" dampratio=\"1\" {range}/>",
                kp_for(k)
            );
        }
        for side in ['l', 'r'] {
            let jn = names::finger_joint(&a.name, side);
            let _ = writeln!(
                x,
                "    <position name=\"{jn}\" joint=\"{jn}\" kp=\"2000\" dampratio=\"1\" ctrlrange=\"0 {FINGER_TRAVEL}\" forcelimited=\"true\" forcerange=\"-40 40\"/>"
            );
        }
    }
    let _ = writeln!(x, "  </actuator>");
    let _ = writeln!(x, "</mujoco>");
    Ok(x)
}

/// A texture (filled with the sheet's image once the model is loaded, [`fill_sheets`]) and a
/// material per sheet.
fn sheet_assets(x: &mut String, scene: &SceneSpec) {
    if scene.sheets.is_empty() {
        return;
    }
    let _ = writeln!(x, "  <asset>");
    for s in &scene.sheets {
        let _ = writeln!(
            x,
            "    <texture name=\"{}\" type=\"2d\" builtin=\"flat\" width=\"{}\" height=\"{}\" rgb1=\"1 1 1\"/>\n    <material name=\"{}\" texture=\"{}\" texrepeat=\"1 1\" texuniform=\"false\" specular=\"0\" shininess=\"0\"/>",
            names::sheet_texture(&s.name),
            s.width,
            s.height,
            s.name,
            names::sheet_texture(&s.name),
        );
    }
    let _ = writeln!(x, "  </asset>");
}

/// Each sheet as a thin box just above the table top that touches nothing.
fn sheets(x: &mut String, scene: &SceneSpec) {
    for s in &scene.sheets {
        const HALF_THICKNESS: f64 = 0.0002;
        let c =
            scene.table_to_world([s.position[0], s.position[1], s.position[2] + HALF_THICKNESS]);
        let _ = writeln!(
            x,
            "    <geom name=\"{}\" type=\"box\" pos=\"{}\" euler=\"0 0 {}\" size=\"{} {} {HALF_THICKNESS}\" material=\"{}\" contype=\"0\" conaffinity=\"0\"/>",
            s.name,
            v3(c),
            scene.table.yaw + s.yaw,
            s.size[0] / 2.0,
            s.size[1] / 2.0,
            s.name,
        );
    }
}

/// Copy each sheet's image into its texture of the loaded `model` (before any renderer uploads
/// the textures).
pub fn fill_sheets(
    model: &mut mujoco_rs::prelude::MjModel,
    scene: &SceneSpec,
) -> Result<(), MujocoError> {
    use mujoco_rs::prelude::MjtObjBase;
    for s in &scene.sheets {
        let name = names::sheet_texture(&s.name);
        let id = model
            .name_to_id(MjtObjBase::mjOBJ_TEXTURE, &name)
            .ok_or_else(|| MujocoError::Unknown {
                kind: "texture",
                name: name.clone(),
            })?;
        let adr = usize::try_from(model.tex_adr()[id]).map_err(|_| MujocoError::Load {
            reason: format!("texture '{name}' is not embedded in the model"),
        })?;
        let channels = model.tex_nchannel()[id] as usize;
        let (w, h) = (
            model.tex_width()[id] as usize,
            model.tex_height()[id] as usize,
        );
        if (w, h) != (s.width as usize, s.height as usize) || channels == 0 {
            return Err(MujocoError::Load {
                reason: format!(
                    "texture '{name}' is {w}x{h}x{channels}, the sheet {}x{}",
                    s.width, s.height
                ),
            });
        }
        let data = &mut model.tex_data_mut()[adr..adr + w * h * channels];
        for (px, &g) in data.chunks_exact_mut(channels).zip(&s.gray) {
            px[..channels.min(3)].fill(g);
        }
    }
    Ok(())
}

/// Where an unused hand waits: out of sight below the floor.
pub fn hand_parking(slot: usize) -> [f64; 3] {
    [0.0, slot as f64, FLOOR_Z - 2.0]
}

/// MJCF `xyaxes` of a camera at `pos` looking at `target`: MuJoCo cameras look along their
/// -z with +y up; world z is "up" unless the camera looks straight down or up.
pub fn camera_xyaxes(pos: [f64; 3], target: [f64; 3]) -> String {
    let z = (Vector3::from(pos) - Vector3::from(target)).normalize();
    let up = if z.cross(&Vector3::z()).norm() < 1e-6 {
        Vector3::x()
    } else {
        Vector3::z()
    };
    let xa = up.cross(&z).normalize();
    let ya = z.cross(&xa);
    format!("{} {} {} {} {} {}", xa.x, xa.y, xa.z, ya.x, ya.y, ya.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ObjectSpec;

    fn baxter_xml(scene: &SceneSpec) -> Result<String, MujocoError> {
        let robot = teamtree_urdf::baxter();
        let arms = arms_of(&robot, &teamtree_urdf::BAXTER_ARMS)?;
        generate(scene, &robot, &arms)
    }

    #[test]
    fn baxter_gets_servos_on_both_arms_and_fingers_and_welds_per_object() {
        let mut scene = SceneSpec::default();
        scene.objects.push(ObjectSpec::new(
            "cup",
            Shape::Cylinder {
                radius: 0.03,
                height: 0.1,
            },
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0],
        ));
        let xml = baxter_xml(&scene).unwrap();
        for j in [
            "left_s0",
            "left_w2",
            "right_e1",
            "left_finger_l_joint",
            "right_finger_r_joint",
        ] {
            assert!(
                xml.contains(&format!("<position name=\"{j}\" joint=\"{j}\"")),
                "{j}"
            );
        }
        assert_eq!(xml.matches("<position ").count(), 18);
        // Only the 14 arm joints and 4 finger joints move; the head pan stays fixed.
        assert_eq!(xml.matches("type=\"hinge\"").count(), 14);
        assert!(!xml.contains("name=\"head_pan\" type"));
        // One weld per gripper and hand slot for the cup.
        assert_eq!(xml.matches("<weld ").count(), 2 + 2);
        // The cup stands on the table: centre half its height above the top.
        assert!(
            xml.contains("<body name=\"cup\" pos=\"0.65 0 -0.1500"),
            "{xml}"
        );
    }

    #[test]
    fn a_mesh_collision_is_refused_with_the_link_named() {
        let urdf = r#"<robot name="m">
  <link name="base"/>
  <link name="tip"><collision><geometry><mesh filename="x.stl"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;
        let robot = RobotModel::from_urdf_str(urdf).unwrap();
        let arms = arms_of(&robot, &["tip"]).unwrap();
        let e = generate(&SceneSpec::default(), &robot, &arms).unwrap_err();
        assert!(
            e.to_string().contains("link 'tip' collision 0 is a mesh"),
            "{e}"
        );
    }

    #[test]
    fn camera_axes_look_at_the_target() {
        let axes: Vec<f64> = camera_xyaxes([1.0, 0.0, 0.0], [0.0, 0.0, 0.0])
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect();
        // At +x looking along -x with z up: image right is +y, camera z (backwards) is +x.
        let x = Vector3::new(axes[0], axes[1], axes[2]);
        let y = Vector3::new(axes[3], axes[4], axes[5]);
        let z = x.cross(&y);
        assert!((x - Vector3::y()).norm() < 1e-12, "image right");
        assert!(
            (z - Vector3::x()).norm() < 1e-12,
            "camera -z points at the target"
        );
        assert!((y - Vector3::z()).norm() < 1e-12, "image up is world up");
    }
}
