//! The twin's physics behind the HAL traits: arm tracking, grasping, misses, drops, the hand.

use std::time::Duration;

use teamtree_hal::{Arm, Gripper, GripperStatus, JointTrajectory, MotionStatus};
use teamtree_kinematics::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use teamtree_kinematics::{time_path, ArmKinematics, IkOptions, PosturePreference, TimingConfig};
use teamtree_mujoco::{MujocoTwin, ObjectSpec, SceneSpec, Shape};

const BOX: [f64; 3] = [0.03, 0.03, 0.05];

fn scene_with_box() -> SceneSpec {
    let mut s = SceneSpec::default();
    s.objects.push(ObjectSpec::new(
        "block",
        Shape::Box { size: BOX },
        [0.9, 0.8, 0.1, 1.0],
        [-0.05, 0.25, 0.0],
    ));
    s.objects.push(ObjectSpec::new(
        "cup",
        Shape::Cylinder {
            radius: 0.03,
            height: 0.09,
        },
        [0.9, 0.1, 0.1, 1.0],
        [0.1, -0.3, 0.0],
    ));
    s
}

fn left_kin() -> ArmKinematics {
    ArmKinematics::from_model(&teamtree_urdf::baxter(), "left_gripper").unwrap()
}

/// Gripper pointing down (z to -world z), fingers closing along world y.
fn down_at(p: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn ik(kin: &ArmKinematics, target: &Isometry3<f64>, seed: &[f64]) -> Vec<f64> {
    let opts = IkOptions {
        tolerance: 1e-4,
        timeout: Duration::from_millis(500),
        ..IkOptions::default()
    };
    kin.ik_with_preference(
        target,
        seed,
        &opts,
        &PosturePreference::baxter_elbow_up(None),
    )
    .unwrap_or_else(|f| panic!("IK failed for {target:?}: {f:?}"))
    .q
}

fn path(kin: &ArmKinematics, waypoints: &[Vec<f64>]) -> JointTrajectory {
    time_path(kin, waypoints, &TimingConfig::default()).unwrap()
}

/// Steps until the motion finishes (or `limit` of sim time); returns its status.
fn run(twin: &MujocoTwin, h: &dyn teamtree_hal::MotionHandle, limit: f64) -> MotionStatus {
    let dt = twin.timestep();
    let steps = (limit / dt.as_secs_f64()) as usize;
    for _ in 0..steps {
        if h.status().is_finished() {
            break;
        }
        twin.step();
    }
    h.status()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn arm_trajectory_ends_at_its_target_and_matches_kinematics() {
    let twin = MujocoTwin::baxter(scene_with_box()).unwrap();
    let arm = twin.arm("left").unwrap();
    let kin = left_kin();
    let q0 = arm.joint_state().unwrap().positions;
    let goal = ik(&kin, &down_at([0.75, 0.35, 0.05]), &kin.mid_limits());
    let traj = path(&kin, &[q0, goal.clone()]);
    let duration = traj.duration().as_secs_f64();
    let h = arm.send_trajectory(traj).unwrap();
    let status = run(&twin, h.as_ref(), duration + 3.0);
    assert_eq!(status, MotionStatus::Succeeded);
    let q = arm.joint_state().unwrap().positions;
    for (k, (a, b)) in q.iter().zip(&goal).enumerate() {
        assert!((a - b).abs() <= 0.01, "joint {k}: {a} vs {b}");
    }
    // The MJCF built from the URDF puts the gripper where the kinematics says it is.
    let fk = kin.fk(&q).unwrap().translation.vector;
    let sim = twin.link_position("left_gripper").unwrap();
    assert!(
        dist([fk.x, fk.y, fk.z], sim) < 0.005,
        "fk {fk:?} vs sim {sim:?}"
    );
    assert!(dist(sim, [0.75, 0.35, 0.05]) < 0.02, "{sim:?}");
    assert!(
        twin.now().as_secs_f64() >= duration,
        "the clock follows the physics"
    );
}

/// Moves the left gripper over the block, down around it, grips, returns the grasp q.
fn grasp_block(twin: &MujocoTwin) -> (Vec<f64>, teamtree_mujoco::Pose) {
    let arm = twin.arm("left").unwrap();
    let gripper = twin.gripper("left").unwrap();
    let kin = left_kin();
    let block = twin.object_pose("block").unwrap();
    let c = block.position;
    let q0 = arm.joint_state().unwrap().positions;
    let above = ik(&kin, &down_at([c[0], c[1], c[2] + 0.15]), &kin.mid_limits());
    let mut down = vec![above.clone()];
    for k in 1..=5 {
        let z = c[2] + 0.15 - 0.14 * k as f64 / 5.0;
        let last = down.last().unwrap().clone();
        down.push(ik(&kin, &down_at([c[0], c[1], z]), &last));
    }
    let h = arm.send_trajectory(path(&kin, &[q0, above])).unwrap();
    assert_eq!(run(twin, h.as_ref(), 15.0), MotionStatus::Succeeded);
    let h = arm.send_trajectory(path(&kin, &down)).unwrap();
    assert_eq!(run(twin, h.as_ref(), 10.0), MotionStatus::Succeeded);
    let before = twin.object_pose("block").unwrap();
    assert!(
        dist(before.position, c) < 0.01,
        "descending must not knock the block: {before:?}"
    );
    let h = gripper.grip(30.0).unwrap();
    assert_eq!(run(twin, h.as_ref(), 3.0), MotionStatus::Succeeded);
    (down.last().unwrap().clone(), before)
}

#[test]
fn grip_on_an_object_holds_it_and_it_lifts_with_the_gripper() {
    let twin = MujocoTwin::baxter(scene_with_box()).unwrap();
    let gripper = twin.gripper("left").unwrap();
    let (q_grasp, on_table) = grasp_block(&twin);
    let s = gripper.state().unwrap();
    assert_eq!(s.status, GripperStatus::Gripping);
    assert_eq!(gripper.held().as_deref(), Some("block"));
    // Closed on a 3 cm block: the fingers stop at the block, not at closed.
    let expect =
        (BOX[1] / 2.0 - teamtree_mujoco::mjcf::FINGER_GAP) / teamtree_mujoco::mjcf::FINGER_TRAVEL;
    assert!(
        (s.opening - expect).abs() < 0.12,
        "opening {} vs {expect}",
        s.opening
    );

    let kin = left_kin();
    let c = on_table.position;
    let up = ik(&kin, &down_at([c[0], c[1], c[2] + 0.2]), &q_grasp);
    let arm = twin.arm("left").unwrap();
    let h = arm.send_trajectory(path(&kin, &[q_grasp, up])).unwrap();
    assert_eq!(run(&twin, h.as_ref(), 10.0), MotionStatus::Succeeded);
    let lifted = twin.object_pose("block").unwrap();
    assert!(
        lifted.position[2] > c[2] + 0.15,
        "block at {:?}, was {:?}",
        lifted.position,
        c
    );
    let g = twin.link_position("left_gripper").unwrap();
    assert!(
        dist([g[0], g[1], g[2] - 0.01], lifted.position) < 0.02,
        "block {lifted:?} gripper {g:?}"
    );
    assert_eq!(gripper.state().unwrap().status, GripperStatus::Gripping);

    // Fault injection: the block drops back onto the table.
    assert_eq!(twin.drop_object("left").unwrap().as_deref(), Some("block"));
    twin.advance(Duration::from_secs(1));
    let dropped = twin.object_pose("block").unwrap();
    let table_z = twin.scene().table.top_center[2];
    assert!(
        (dropped.position[2] - table_z).abs() < 0.06,
        "dropped block at {:?}, table top at z={table_z}",
        dropped.position
    );
    let s = gripper.state().unwrap();
    assert_eq!(s.status, GripperStatus::Missed);
    assert_eq!(gripper.held(), None);
}

#[test]
fn grip_on_nothing_is_missed_and_open_reopens() {
    let twin = MujocoTwin::baxter(scene_with_box()).unwrap();
    let gripper = twin.gripper("right").unwrap();
    assert_eq!(gripper.state().unwrap().status, GripperStatus::Open);
    let h = gripper.grip(20.0).unwrap();
    assert_eq!(gripper.state().unwrap().status, GripperStatus::Moving);
    assert_eq!(run(&twin, h.as_ref(), 3.0), MotionStatus::Succeeded);
    let s = gripper.state().unwrap();
    assert_eq!(s.status, GripperStatus::Missed);
    assert!(s.opening < 0.05, "closed all the way: {}", s.opening);
    assert_eq!(gripper.held(), None);
    let h = gripper.open().unwrap();
    assert_eq!(run(&twin, h.as_ref(), 3.0), MotionStatus::Succeeded);
    let s = gripper.state().unwrap();
    assert_eq!(s.status, GripperStatus::Open);
    assert!(s.opening > 0.95, "{}", s.opening);
    // Nothing was dropped: the drop injection reports no object.
    assert_eq!(twin.drop_object("right").unwrap(), None);
}

#[test]
fn a_new_trajectory_cancels_the_running_one_and_stop_holds() {
    let twin = MujocoTwin::baxter(scene_with_box()).unwrap();
    let arm = twin.arm("right").unwrap();
    let kin = ArmKinematics::from_model(&teamtree_urdf::baxter(), "right_gripper").unwrap();
    let q0 = arm.joint_state().unwrap().positions;
    let mut far = q0.clone();
    far[0] += 0.8;
    let h1 = arm.send_trajectory(path(&kin, &[q0.clone(), far])).unwrap();
    twin.advance(Duration::from_millis(300));
    assert_eq!(h1.status(), MotionStatus::Running);
    let q_mid = arm.joint_state().unwrap().positions;
    let h2 = arm
        .send_trajectory(path(&kin, &[q_mid.clone(), q0.clone()]))
        .unwrap();
    assert_eq!(h1.status(), MotionStatus::Cancelled);
    twin.advance(Duration::from_millis(200));
    arm.stop().unwrap();
    assert_eq!(h2.status(), MotionStatus::Cancelled);
    let held = arm.joint_state().unwrap().positions;
    twin.advance(Duration::from_secs(1));
    let after = arm.joint_state().unwrap().positions;
    for (a, b) in held.iter().zip(&after) {
        assert!(
            (a - b).abs() < 0.02,
            "stop holds position: {held:?} -> {after:?}"
        );
    }
}

#[test]
fn trajectory_outside_limits_or_with_wrong_joints_is_rejected() {
    let twin = MujocoTwin::baxter(scene_with_box()).unwrap();
    let arm = twin.arm("left").unwrap();
    let kin = left_kin();
    let q0 = arm.joint_state().unwrap().positions;
    let mut t = path(
        &kin,
        &[
            q0.clone(),
            q0.clone().into_iter().map(|q| q + 0.1).collect(),
        ],
    );
    t.points.last_mut().unwrap().positions[0] = 5.0;
    let Err(e) = arm.send_trajectory(t) else {
        panic!("accepted")
    };
    assert!(
        matches!(e, teamtree_hal::HalError::LimitExceeded { ref joint, .. } if joint == "left_s0"),
        "{e}"
    );
    let mut t = path(
        &kin,
        &[q0.clone(), q0.into_iter().map(|q| q + 0.1).collect()],
    );
    t.joint_names[0] = "right_s0".into();
    let Err(e) = arm.send_trajectory(t) else {
        panic!("accepted")
    };
    assert!(
        matches!(e, teamtree_hal::HalError::JointMismatch { .. }),
        "{e}"
    );
}

#[test]
fn the_hand_moves_to_its_target_and_carries_an_object() {
    let twin = MujocoTwin::baxter(scene_with_box()).unwrap();
    let cup = twin.object_pose("cup").unwrap().position;
    twin.add_hand("alice", [cup[0] + 0.4, cup[1], cup[2] + 0.3])
        .unwrap();
    assert_eq!(twin.hand_names(), vec!["alice".to_string()]);
    let over = [cup[0], cup[1], cup[2] + 0.06];
    twin.set_hand_target("alice", over, 1.0).unwrap();
    twin.advance(Duration::from_millis(200));
    let mid = twin.hand_position("alice").unwrap();
    assert!(
        dist(mid, over) > 0.2,
        "moves at 1 m/s, not at once: {mid:?}"
    );
    twin.advance(Duration::from_secs(1));
    assert!(dist(twin.hand_position("alice").unwrap(), over) < 1e-9);
    twin.hand_grab("alice", "cup", 0.1).unwrap();
    assert_eq!(twin.hand_carrying("alice").unwrap().as_deref(), Some("cup"));
    let dest = [cup[0] + 0.1, cup[1] + 0.2, cup[2] + 0.3];
    twin.set_hand_target("alice", dest, 1.0).unwrap();
    twin.advance(Duration::from_secs(2));
    let carried = twin.object_pose("cup").unwrap().position;
    assert!(
        dist(carried, [dest[0], dest[1], dest[2] - 0.06]) < 0.01,
        "{carried:?}"
    );
    assert_eq!(twin.hand_release("alice").unwrap().as_deref(), Some("cup"));
    twin.advance(Duration::from_secs(1));
    let fell = twin.object_pose("cup").unwrap().position;
    assert!(fell[2] < carried[2] - 0.2, "released cup falls: {fell:?}");
    // Too far to grab; unknown hands and a full set of slots are errors that say so.
    let e = twin.hand_grab("alice", "block", 0.1).unwrap_err();
    assert!(e.to_string().contains("hand_grab(alice, block)"), "{e}");
    assert!(twin.hand_position("bob").is_err());
    twin.add_hand("bob", [1.0, 0.0, 0.0]).unwrap();
    let e = twin.add_hand("carol", [1.0, 0.0, 0.0]).unwrap_err();
    assert!(e.to_string().contains("all 2 hand slots"), "{e}");
}

/// The points of `t` from `from` to `to`, times re-based to start at zero.
fn segment(t: &JointTrajectory, from: Duration, to: Duration) -> JointTrajectory {
    let points = t
        .points
        .iter()
        .filter(|p| p.time_from_start >= from && p.time_from_start <= to)
        .map(|p| teamtree_hal::TrajectoryPoint {
            time_from_start: p.time_from_start - from,
            ..p.clone()
        })
        .collect();
    JointTrajectory {
        joint_names: t.joint_names.clone(),
        points,
    }
}

#[test]
fn planned_pick_and_place_moves_the_object_to_its_target() {
    use teamtree_kinematics::{plan_pick_and_place, PickPlaceConfig};
    let twin = MujocoTwin::baxter(scene_with_box()).unwrap();
    let arm = twin.arm("left").unwrap();
    let gripper = twin.gripper("left").unwrap();
    let kin = left_kin();
    let table_c = twin.scene().table.top_center;
    let table = Isometry3::translation(table_c[0], table_c[1], table_c[2]);
    let c = twin.object_pose("block").unwrap().position;
    // Object and target frames in the table frame: pads centred 1 cm above the block's centre.
    let tc = twin.scene().world_to_table(c);
    let object = Isometry3::translation(tc[0], tc[1], tc[2] + 0.01);
    let target = Isometry3::translation(tc[0] + 0.05, tc[1] - 0.15, tc[2] + 0.01);
    let goal = [c[0] + 0.05, c[1] - 0.15, c[2]];
    let q0 = arm.joint_state().unwrap().positions;
    let plan = plan_pick_and_place(
        &kin,
        &table,
        &object,
        &target,
        &q0,
        &PickPlaceConfig::default(),
    )
    .unwrap();
    let t = &plan.trajectory;
    let to_grasp = segment(t, Duration::ZERO, plan.grasp_time);
    let carry = segment(t, plan.grasp_time, plan.release_time);
    let away = segment(t, plan.release_time, t.duration());

    let h = arm.send_trajectory(to_grasp).unwrap();
    assert_eq!(run(&twin, h.as_ref(), 20.0), MotionStatus::Succeeded);
    let h = gripper.grip(30.0).unwrap();
    assert_eq!(run(&twin, h.as_ref(), 3.0), MotionStatus::Succeeded);
    assert_eq!(gripper.state().unwrap().status, GripperStatus::Gripping);
    let h = arm.send_trajectory(carry).unwrap();
    assert_eq!(run(&twin, h.as_ref(), 20.0), MotionStatus::Succeeded);
    let h = gripper.open().unwrap();
    assert_eq!(run(&twin, h.as_ref(), 3.0), MotionStatus::Succeeded);
    let h = arm.send_trajectory(away).unwrap();
    assert_eq!(run(&twin, h.as_ref(), 20.0), MotionStatus::Succeeded);
    twin.advance(Duration::from_millis(500));
    let placed = twin.object_pose("block").unwrap().position;
    assert!(
        dist(placed, goal) < 0.02,
        "block at {placed:?}, asked for {goal:?}"
    );
}
