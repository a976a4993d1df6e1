//! Baxter's two arms as two teammates on the seed's tea-table task: each arm runs its own copy
//! of the tree, they agree over the in-process network who takes which object, and every PLACE
//! becomes an IK-planned, jerk-limited trajectory on a (kinematic) arm with a gripper, through
//! the same HAL traits and safety wrapper the robot uses.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use teamtree_hal::{Arm, Clock, Gripper, GripperStatus, MotionHandle, SafeArm, SimClock, Time};
use teamtree_kinematics::nalgebra::{Isometry3, Vector3};
use teamtree_kinematics::{plan_pick_and_place, ArmKinematics, PickPlaceConfig};
use teamtree_runtime::{
    Agent, AgentConfig, AgentId, Decision, InProcNetwork, LinkConfig, RobotYields, Transport,
};
use teamtree_sim::{KinematicArm, SimGripper};
use teamtree_tree::{parse, FlatTree, NodeId};

type World = Arc<Mutex<BTreeMap<String, Vector3<f64>>>>;

struct Job {
    node: NodeId,
    object: String,
    target: Vector3<f64>,
    start: Time,
    grasp: Time,
    release: Time,
    motion: Box<dyn MotionHandle>,
    gripped: bool,
    released: bool,
}

struct Robot {
    agent: Agent,
    transport: teamtree_runtime::InProcTransport,
    kin: ArmKinematics,
    arm: SafeArm<KinematicArm>,
    gripper: SimGripper,
    job: Option<Job>,
    log: Vec<(Time, String)>,
}

fn table() -> Isometry3<f64> {
    Isometry3::translation(0.65, 0.0, -0.20)
}

fn tip_in_table(kin: &ArmKinematics, arm: &dyn Arm) -> Vector3<f64> {
    let q = arm.joint_state().map(|s| s.positions).unwrap_or_default();
    let tip = kin
        .fk(&q)
        .map(|p| p.translation.vector)
        .unwrap_or_else(|_| Vector3::new(f64::NAN, 0.0, 0.0));
    table().inverse_transform_point(&tip.into()).coords
}

#[test]
fn both_arms_place_every_object_at_its_target_in_order() {
    let tree = Arc::new(FlatTree::new(
        &parse("(((PLACE cup)AND(PLACE teapot))THEN((PLACE apple)AND(PLACE burger)))")
            .expect("valid"),
    ));
    // Object and target positions in the table frame (x forward, y left, z up), metres.
    let start: BTreeMap<&str, [f64; 3]> = [
        ("cup", [0.0, 0.30, 0.04]),
        ("teapot", [0.05, -0.30, 0.04]),
        ("apple", [-0.05, 0.20, 0.04]),
        ("burger", [0.0, -0.20, 0.04]),
    ]
    .into();
    let goal: BTreeMap<&str, [f64; 3]> = [
        ("cup", [-0.10, 0.15, 0.04]),
        ("teapot", [-0.10, -0.15, 0.04]),
        ("apple", [0.05, 0.35, 0.04]),
        ("burger", [0.05, -0.35, 0.04]),
    ]
    .into();
    let world: World = Arc::new(Mutex::new(
        start
            .iter()
            .map(|(k, v)| (k.to_string(), Vector3::from(*v)))
            .collect(),
    ));

    let clock = SimClock::new();
    let clock_arc: Arc<dyn Clock> = Arc::new(clock.clone());
    let net = InProcNetwork::new(LinkConfig::default(), 7, clock_arc.clone());
    let model = teamtree_urdf::baxter();
    let team: std::collections::BTreeSet<AgentId> =
        [AgentId::new("left"), AgentId::new("right")].into();
    let tuck = |side: &str| {
        if side == "left" {
            vec![-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5]
        } else {
            vec![0.08, -1.0, 1.19, 1.94, -0.67, 1.03, 0.5]
        }
    };
    let mut robots: Vec<Robot> = ["left", "right"]
        .iter()
        .map(|side| {
            let kin =
                ArmKinematics::from_model(&model, &format!("{side}_gripper")).expect("Baxter arm");
            let arm = SafeArm::new(
                KinematicArm::new(side, kin.limits().to_vec(), &tuck(side), clock_arc.clone())
                    .expect("arm"),
            );
            // The gripper closes on whatever object sits within 2 cm of its fingertips.
            let probe_world = world.clone();
            let probe_kin = kin.clone();
            let probe_arm = arm.inner().clone();
            let probe: teamtree_sim::ObjectProbe = Arc::new(move || {
                let tip = tip_in_table(&probe_kin, &probe_arm);
                let w = probe_world.lock().unwrap_or_else(|p| p.into_inner());
                w.iter()
                    .find(|(_, p)| (*p - tip).norm() < 0.02)
                    .map(|(k, _)| k.clone())
            });
            let gripper = SimGripper::new(
                &format!("{side}_gripper"),
                Duration::from_millis(300),
                clock_arc.clone(),
                probe,
            );
            let mut agent = Agent::new(
                AgentConfig {
                    team: Some(team.clone()),
                    ..AgentConfig::robot(side)
                },
                tree.clone(),
            );
            // Activation potential: the nearer arm is the better one for an object.
            let shoulder_y = if *side == "left" { 0.25 } else { -0.25 };
            for b in &tree.behaviors {
                let obj = tree
                    .node(*b)
                    .behavior()
                    .map(|x| x.object.clone())
                    .unwrap_or_default();
                let p = start
                    .get(obj.as_str())
                    .map(|p| 1.0 / (0.1 + (p[1] - shoulder_y).abs()))
                    .unwrap_or(0.0);
                agent.set_potential(*b, p);
            }
            Robot {
                transport: net.endpoint(agent.id()),
                agent,
                kin,
                arm,
                gripper,
                job: None,
                log: Vec::new(),
            }
        })
        .collect();

    let cfg = PickPlaceConfig::default();
    let mut t = Time::ZERO;
    let mut done_at: BTreeMap<String, (Time, Time, String)> = BTreeMap::new();
    while t < Time::from_secs_f64(300.0) && !robots.iter().all(|r| r.agent.task_done()) {
        clock.set(t);
        for r in robots.iter_mut() {
            for m in r.transport.drain().expect("in-proc") {
                r.agent.receive(m, t);
            }
            for d in r.agent.tick(t, &mut RobotYields) {
                if let Decision::Start(node) = d {
                    let object = tree
                        .node(node)
                        .behavior()
                        .map(|b| b.object.clone())
                        .unwrap_or_default();
                    let obj = world.lock().unwrap_or_else(|p| p.into_inner())[&object];
                    let target = Vector3::from(goal[object.as_str()]);
                    let q = r.arm.joint_state().expect("state").positions;
                    let plan = plan_pick_and_place(
                        &r.kin,
                        &table(),
                        &Isometry3::translation(obj.x, obj.y, obj.z),
                        &Isometry3::translation(target.x, target.y, target.z),
                        &q,
                        &cfg,
                    )
                    .unwrap_or_else(|e| panic!("{} cannot plan {object}: {e}", r.agent.id()));
                    let motion = r
                        .arm
                        .send_trajectory(plan.trajectory.clone())
                        .unwrap_or_else(|e| panic!("safety wrapper refused: {e}"));
                    r.gripper.open().expect("open");
                    r.log.push((t, format!("starts {object}")));
                    r.job = Some(Job {
                        node,
                        object,
                        target,
                        start: t,
                        grasp: t + plan.grasp_time,
                        release: t + plan.release_time,
                        motion,
                        gripped: false,
                        released: false,
                    });
                }
            }
            if let Some(m) = r.agent.take_outbox() {
                r.transport.publish(&m).expect("in-proc");
            }
        }
        // Devices run on the simulated clock: grasp, carry, release.
        for r in robots.iter_mut() {
            let Some(job) = r.job.as_mut() else { continue };
            if !job.gripped && t >= job.grasp {
                r.gripper.grip(40.0).expect("grip");
                job.gripped = true;
            }
            if job.gripped
                && !job.released
                && r.gripper.state().expect("state").status == GripperStatus::Gripping
            {
                // The held object moves with the fingertips.
                let tip = tip_in_table(&r.kin, &r.arm);
                world
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .insert(job.object.clone(), tip);
            }
            if job.gripped && !job.released && t >= job.release {
                assert_eq!(
                    r.gripper.held().as_deref(),
                    Some(job.object.as_str()),
                    "{} grasped the wrong thing",
                    r.agent.id()
                );
                r.gripper.open().expect("open");
                job.released = true;
            }
            if job.released && job.motion.status().is_finished() {
                let placed = world.lock().unwrap_or_else(|p| p.into_inner())[&job.object];
                assert!(
                    (placed - job.target).norm() < 0.02,
                    "{} placed {} {:.3} m from its target",
                    r.agent.id(),
                    job.object,
                    (placed - job.target).norm()
                );
                done_at.insert(job.object.clone(), (job.start, t, r.agent.id().to_string()));
                r.agent.finish(job.node, t);
                r.job = None;
            }
        }
        t = t + Duration::from_millis(20);
    }
    assert!(
        robots.iter().all(|r| r.agent.task_done()),
        "task not done by {t}: {done_at:?}"
    );
    assert_eq!(done_at.len(), 4);
    // THEN: apple and burger start only after cup and teapot are placed.
    let first = done_at["cup"].1.max(done_at["teapot"].1);
    assert!(
        done_at["apple"].0 >= first && done_at["burger"].0 >= first,
        "{done_at:?}"
    );
    // No fixed allocation, but the nearer arm wins each object here.
    assert_eq!(done_at["cup"].2, "left");
    assert_eq!(done_at["teapot"].2, "right");
}
