//! The twins a scenario runs on: the kinematic twin, and the MuJoCo twin built from the
//! scenario's table and objects.

use teamtree_sim::{KinematicTwin, ObjectSpec, TwinConfig};

use super::error::RunError;
use super::scenario::Scenario;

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

/// The MuJoCo twin for the scenario: the same table and objects, as boxes standing on the
/// table. The twin's fingers open 6.2 cm, so an object is modelled at most 5 cm wide where it
/// is grasped; its height is kept.
pub fn mujoco_twin(s: &Scenario) -> Result<teamtree_mujoco::MujocoTwin, RunError> {
    use teamtree_mujoco::{CameraMode, HandSpec, SceneSpec, Shape, TableSpec};
    let humans = s.file.agents.humans.len();
    let scene = SceneSpec {
        table: TableSpec {
            top_center: s.file.table,
            ..TableSpec::default()
        },
        objects: s
            .file
            .objects
            .iter()
            .map(|o| {
                teamtree_mujoco::ObjectSpec::new(
                    &o.name,
                    Shape::Box {
                        size: [o.size[0].min(0.05), o.size[1].min(0.05), o.size[2]],
                    },
                    [0.8, 0.5, 0.3, 1.0],
                    [o.pose[0], o.pose[1], 0.0],
                )
            })
            .collect(),
        hands: HandSpec {
            slots: humans.max(1),
            ..HandSpec::default()
        },
        ..SceneSpec::default()
    };
    teamtree_mujoco::MujocoTwin::new(
        scene,
        &teamtree_urdf::baxter(),
        &teamtree_urdf::BAXTER_ARMS,
        CameraMode::Oracle,
    )
    .map_err(|e| RunError::NotAvailable {
        what: "backend: mujoco".into(),
        reason: e.to_string(),
    })
}
