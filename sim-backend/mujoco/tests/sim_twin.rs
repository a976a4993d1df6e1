//! The MuJoCo twin behind `teamtree_sim::Twin`: table-frame points, named hands, stepping.

use std::sync::Arc;
use std::time::Duration;

use teamtree_hal::{Clock, GripperStatus, Time};
use teamtree_mujoco::{MujocoTwin, ObjectSpec, SceneSpec, Shape};
use teamtree_sim::{Side, Twin, TwinError};

fn twin() -> Arc<dyn Twin> {
    let mut s = SceneSpec::default();
    s.objects.push(ObjectSpec::new(
        "cup",
        Shape::Cylinder {
            radius: 0.03,
            height: 0.1,
        },
        [0.2, 0.4, 0.9, 1.0],
        [0.1, -0.2, 0.0],
    ));
    Arc::new(MujocoTwin::baxter(s).unwrap())
}

#[test]
fn twin_trait_uses_the_table_frame_and_moves_hands_on_sim_time() {
    let t = twin();
    assert_eq!(t.table_origin(), [0.65, 0.0, -0.20]);
    t.step(Duration::from_millis(500)).unwrap();
    assert_eq!(t.clock().now(), Time::from_millis(500));
    // Steps shorter than the 2 ms physics step add up instead of being lost.
    for _ in 0..10 {
        t.step(Duration::from_micros(700)).unwrap();
    }
    assert_eq!(t.clock().now(), Time::from_millis(506));
    // The cup rests on the table: its centre is half its height above the table frame origin.
    let cup = t.object("cup").unwrap();
    assert!(
        (cup[0] - 0.1).abs() < 1e-3 && (cup[1] + 0.2).abs() < 1e-3,
        "{cup:?}"
    );
    assert!((cup[2] - 0.05).abs() < 2e-3, "{cup:?}");
    assert!(matches!(
        t.object("kettle"),
        Err(TwinError::UnknownObject { .. })
    ));

    t.add_hand("bob", [0.4, -0.2, 0.3]).unwrap();
    let h = t.hand("bob").unwrap();
    assert!((h.position[0] - 0.4).abs() < 1e-9 && (h.position[2] - 0.3).abs() < 1e-9);
    assert!(matches!(
        t.attach("bob", "cup"),
        Err(TwinError::CannotAttach { .. })
    ));
    t.set_hand_target("bob", [0.1, -0.2, 0.11], 0.5).unwrap();
    t.step(Duration::from_secs(2)).unwrap();
    let h = t.hand("bob").unwrap();
    assert!((h.position[2] - 0.11).abs() < 1e-9, "{h:?}");
    t.attach("bob", "cup").unwrap();
    t.set_hand_target("bob", [0.1, 0.1, 0.2], 0.5).unwrap();
    t.step(Duration::from_secs(2)).unwrap();
    let cup = t.object("cup").unwrap();
    assert!(
        (cup[1] - 0.1).abs() < 0.01 && (cup[2] - 0.14).abs() < 0.01,
        "{cup:?}"
    );
    assert_eq!(t.hand("bob").unwrap().carrying.as_deref(), Some("cup"));
    assert_eq!(t.detach("bob").unwrap().as_deref(), Some("cup"));
    assert!(matches!(
        t.hand("nobody"),
        Err(TwinError::UnknownHand { .. })
    ));

    // Devices come through the trait.
    assert_eq!(t.arm(Side::Right).name(), "right");
    assert_eq!(t.arm(Side::Left).joint_names()[0], "left_s0");
    assert_eq!(
        t.gripper(Side::Left).state().unwrap().status,
        GripperStatus::Open
    );
    assert!(t.camera("kinect").is_some() && t.camera("nope").is_none());
    // The arms start where the kinematic twin's do.
    let q = t.arm(Side::Left).joint_state().unwrap().positions;
    assert!((q[3] - 1.94).abs() < 0.01, "{q:?}");
}
