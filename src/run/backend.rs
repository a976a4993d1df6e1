//! The twins a scenario runs on: the kinematic twin, and the MuJoCo twin built from the
//! scenario's table and objects.

use std::sync::Arc;

use teamtree_executor::{ArmExecutor, GRASP_LIFT};
use teamtree_hal::World;
use teamtree_kinematics::ArmKinematics;
use teamtree_sim::{KinematicTwin, ObjectSpec, Side, Twin, TwinConfig};

use super::error::RunError;
use super::scenario::{ObjectFile, Scenario};

/// The executor of the scenario arm `name` on `side` of `twin`: Baxter's kinematics from its
/// URDF, the twin's arm and gripper, objects read from `world`, the scenario's targets (where
/// they go) and pours (what they pour into).
pub fn arm_executor(
    name: &str,
    side: Side,
    twin: &dyn Twin,
    world: Arc<dyn World>,
    s: &Scenario,
) -> Result<ArmExecutor, RunError> {
    let kin = ArmKinematics::from_model(&teamtree_urdf::baxter(), &format!("{side}_gripper"))
        .map_err(|e| RunError::Device {
            agent: name.to_string(),
            reason: e.to_string(),
        })?;
    Ok(ArmExecutor::new(
        name,
        side,
        kin,
        twin.arm(side),
        twin.gripper(side),
        world,
        s.targets(),
    )
    .with_pours(s.pours()))
}

/// The kinematic twin for the scenario.
pub fn kinematic_twin(s: &Scenario) -> Result<KinematicTwin, RunError> {
    Ok(KinematicTwin::baxter(TwinConfig {
        table_origin: s.file.table,
        objects: s
            .file
            .objects
            .iter()
            .map(|o| ObjectSpec {
                name: o.name.clone(),
                position: o.pose,
            })
            .collect(),
        ..TwinConfig::default()
    })?)
}

/// Widest an object may be across the finger gap (table y: the robot grasps from above with
/// the fingers closing along y). The fingers open to 2 x (FINGER_GAP + FINGER_TRAVEL) = 6.2 cm;
/// 5 cm leaves 6 mm each side for the open fingers to pass the object on the way down.
pub const GRASP_WIDTH_MAX: f64 = 0.05;
/// Narrowest across the gap: the closed fingers leave 2 x FINGER_GAP = 2 cm, and an object
/// must stop them before they close.
pub const GRASP_WIDTH_MIN: f64 = 0.025;
/// Clearance kept between an object's top and Baxter's hand when the fingers close on it.
const PALM_MARGIN: f64 = 0.005;

/// The box a scenario object becomes in physics: its real size along x; across the finger
/// gap (y) within [`GRASP_WIDTH_MIN`, `GRASP_WIDTH_MAX`]; its real height unless that would
/// reach the hand: the robot grasps from above at the object's point plus `GRASP_LIFT`
/// (robot.rs), and the hand's collision geometry starts `PALM_CLEARANCE` behind the gripper
/// frame, so an object standing on the table may be at most
/// `pose z + GRASP_LIFT + PALM_CLEARANCE - PALM_MARGIN` tall (7 cm for the examples'
/// z = 4 cm). The size the scenario gives is kept where the fingers and hand allow it.
pub fn physical_size(o: &ObjectFile) -> [f64; 3] {
    let tallest = o.pose[2] + GRASP_LIFT + teamtree_mujoco::mjcf::PALM_CLEARANCE - PALM_MARGIN;
    [
        o.size[0],
        o.size[1].clamp(GRASP_WIDTH_MIN, GRASP_WIDTH_MAX),
        o.size[2].min(tallest).max(0.005),
    ]
}

/// Gap (m) kept between objects' boxes where they start.
const START_GAP: f64 = 0.005;
/// Shortest an object is made along x to keep [`START_GAP`] from its neighbours.
const LENGTH_MIN: f64 = 0.02;

/// [`physical_size`] of every object, then shortened along x where two boxes would start
/// overlapping (or closer than [`START_GAP`]): the kinematic twin's objects are points, so
/// a scenario may put two 10 cm slices of bread 5 cm apart; in physics overlapping boxes
/// push each other apart (into the table) at the first step.
pub fn physical_sizes(objects: &[ObjectFile]) -> Vec<[f64; 3]> {
    let mut sizes: Vec<[f64; 3]> = objects.iter().map(physical_size).collect();
    for i in 0..objects.len() {
        for j in i + 1..objects.len() {
            let (a, b) = (objects[i].pose, objects[j].pose);
            let dy = (a[1] - b[1]).abs();
            if dy >= (sizes[i][1] + sizes[j][1]) / 2.0 + START_GAP {
                continue;
            }
            let dx = (a[0] - b[0]).abs();
            if dx >= (sizes[i][0] + sizes[j][0]) / 2.0 + START_GAP {
                continue;
            }
            let most = (dx - START_GAP).max(LENGTH_MIN);
            sizes[i][0] = sizes[i][0].min(most);
            sizes[j][0] = sizes[j][0].min(most);
        }
    }
    sizes
}

/// An object's colour as RGBA from a name (`red`, `white`, `tan`, ...) or hex (`#rrggbb` or
/// `rrggbb`, any case). `None` for anything else.
pub fn parse_color(text: &str) -> Option<[f64; 4]> {
    let t = text.trim().to_ascii_lowercase();
    let hex = t.strip_prefix('#').unwrap_or(&t);
    if hex.len() == 6 && hex.chars().all(|c| c.is_ascii_hexdigit()) {
        let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).ok();
        return Some([
            f64::from(byte(0)?) / 255.0,
            f64::from(byte(2)?) / 255.0,
            f64::from(byte(4)?) / 255.0,
            1.0,
        ]);
    }
    // Brown and tan are kept darker / yellower than skin (the hand detector segments skin).
    let rgb = match t.as_str() {
        "white" => [0.95, 0.95, 0.95],
        "black" => [0.05, 0.05, 0.05],
        "grey" | "gray" => [0.5, 0.5, 0.5],
        "red" => [0.85, 0.1, 0.1],
        "green" => [0.15, 0.7, 0.2],
        "blue" => [0.15, 0.3, 0.85],
        "yellow" => [0.95, 0.85, 0.1],
        "orange" => [0.95, 0.5, 0.05],
        "purple" => [0.5, 0.2, 0.65],
        "pink" => [0.95, 0.45, 0.7],
        "brown" => [0.35, 0.2, 0.08],
        "tan" => [0.8, 0.7, 0.35],
        "cyan" => [0.1, 0.8, 0.85],
        "magenta" => [0.85, 0.1, 0.8],
        _ => return None,
    };
    Some([rgb[0], rgb[1], rgb[2], 1.0])
}

/// The MuJoCo twin for the scenario: the same table and objects, as boxes standing on the
/// table ([`physical_sizes`]) in the scenario's colours. An object's reported point is the
/// point of the body that starts at the scenario's pose (the poses give every object's
/// point at a height above the table, not its centre), so targets compare as on the
/// kinematic twin.
pub fn mujoco_twin(s: &Scenario) -> Result<teamtree_mujoco::MujocoTwin, RunError> {
    mujoco_twin_with(s, teamtree_mujoco::CameraMode::Oracle, &[])
}

/// [`mujoco_twin`] with its cameras in `mode` (`Rendered` to draw frames), and `extra` cameras
/// beside the Kinect-like one (e.g. Baxter's head and hand cameras).
pub fn mujoco_twin_with(
    s: &Scenario,
    mode: teamtree_mujoco::CameraMode,
    extra: &[teamtree_mujoco::CameraSpec],
) -> Result<teamtree_mujoco::MujocoTwin, RunError> {
    mujoco_twin_dressed(
        s,
        mode,
        extra,
        &[],
        teamtree_mujoco::RenderQuality::default(),
    )
}

/// [`mujoco_twin_with`], with `sheets` lying on the table (a calibration board), the cameras
/// rendered at `render` quality, and, with sheets, a table the fingers stop on (for touching it).
pub fn mujoco_twin_dressed(
    s: &Scenario,
    mode: teamtree_mujoco::CameraMode,
    extra: &[teamtree_mujoco::CameraSpec],
    sheets: &[teamtree_mujoco::SheetSpec],
    render: teamtree_mujoco::RenderQuality,
) -> Result<teamtree_mujoco::MujocoTwin, RunError> {
    use teamtree_mujoco::{HandSpec, SceneSpec, Shape, TableSpec};
    let humans = s.file.agents.humans.len();
    let mut objects = Vec::new();
    let sizes = physical_sizes(&s.file.objects);
    for (i, (o, &size)) in s.file.objects.iter().zip(&sizes).enumerate() {
        let rgba = parse_color(&o.color).ok_or_else(|| RunError::Scenario {
            source_name: s.source.clone(),
            field: format!("objects[{i}].color"),
            reason: format!(
                "'{}' is not a colour name (white, red, tan, ...) or #rrggbb",
                o.color
            ),
        })?;
        let mut spec = teamtree_mujoco::ObjectSpec::new(
            &o.name,
            Shape::Box { size },
            rgba,
            [o.pose[0], o.pose[1], 0.0],
        );
        spec.reference = [0.0, 0.0, o.pose[2] - size[2] / 2.0];
        objects.push(spec);
    }
    let scene = SceneSpec {
        table: TableSpec {
            top_center: s.file.table,
            ..TableSpec::default()
        },
        objects,
        hands: HandSpec {
            slots: humans.max(1),
            ..HandSpec::default()
        },
        cameras: std::iter::once(teamtree_mujoco::CameraSpec::default())
            .chain(extra.iter().cloned())
            .collect(),
        sheets: sheets.to_vec(),
        solid_table: !sheets.is_empty(),
        render,
        ..SceneSpec::default()
    };
    teamtree_mujoco::MujocoTwin::new(
        scene,
        &teamtree_urdf::baxter(),
        &teamtree_urdf::BAXTER_ARMS,
        mode,
    )
    .map_err(|e| RunError::NotAvailable {
        what: "backend: mujoco".into(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_by_name_and_hex() {
        assert_eq!(parse_color("White"), Some([0.95, 0.95, 0.95, 1.0]));
        assert_eq!(parse_color("#FF8000"), Some([1.0, 128.0 / 255.0, 0.0, 1.0]));
        assert_eq!(parse_color("00ff00"), Some([0.0, 1.0, 0.0, 1.0]));
        assert_eq!(parse_color("skin"), None);
        assert_eq!(parse_color("#12345"), None);
    }

    #[test]
    fn physical_size_keeps_what_the_fingers_and_hand_allow() {
        let o = |size: [f64; 3]| ObjectFile {
            name: "x".into(),
            size,
            color: "red".into(),
            pose: [0.0, 0.0, 0.04],
            target: [0.0, 0.0, 0.04],
            pour_into: None,
        };
        // A 15 cm teapot: real length, 5 cm across the fingers, 7 cm tall.
        let s = physical_size(&o([0.15, 0.12, 0.15]));
        assert_eq!(s[0], 0.15);
        assert_eq!(s[1], GRASP_WIDTH_MAX);
        assert!((s[2] - 0.07).abs() < 1e-12, "{s:?}");
        // Small enough: unchanged but for the narrowest width the fingers stop on.
        assert_eq!(physical_size(&o([0.05, 0.04, 0.06])), [0.05, 0.04, 0.06]);
        assert_eq!(physical_size(&o([0.01, 0.01, 0.01]))[1], GRASP_WIDTH_MIN);
    }

    #[test]
    fn boxes_that_would_start_overlapping_are_shortened_along_x() {
        let o = |x: f64, y: f64| ObjectFile {
            name: format!("o{x}{y}"),
            size: [0.10, 0.10, 0.02],
            color: "tan".into(),
            pose: [x, y, 0.04],
            target: [0.0, 0.0, 0.04],
            pour_into: None,
        };
        // Two slices of bread 5 cm apart along x, and one well away along y.
        let s = physical_sizes(&[o(0.0, 0.3), o(-0.05, 0.3), o(0.0, 0.1)]);
        assert!((s[0][0] - 0.045).abs() < 1e-12, "{s:?}");
        assert!((s[1][0] - 0.045).abs() < 1e-12, "{s:?}");
        assert_eq!(s[2][0], 0.10);
    }
}
