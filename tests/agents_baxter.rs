//! `teamtree agent --robot baxter`: Baxter's arms as team members in separate processes, over
//! ROS 2 against the Baxter emulator (the same code as `teamtree baxter-emulator`, run in this
//! test's process so its counters and final joint states can be read), with a static
//! `--world` file. Loopback only: each test re-runs itself in a loopback-only network
//! namespace.
//!
//! Asserted: the two arms complete the tea table, each behavior done exactly once in THEN order
//! (the invariant checker on the agents' lines); every PLACE streams joint commands the emulator
//! applies, none outside the limits; the gripper commands are answered; the final joint states
//! put each gripper within 1 cm of its last IK target (the retreat above its last object), and
//! every release within 1 cm of the object's target; each agent set its limb's speed ratio and
//! command timeout and calibrated its gripper (the emulator starts uncalibrated, as a robot
//! just powered on). An object out of one arm's reach goes to
//! the other arm with no question; a missed grip opens the seed's fault dialogue on the agent's
//! speech; bad input exits 2 before anything reaches the robot.

mod agents;

use std::net::{IpAddr, Ipv4Addr};
use std::sync::Arc;
use std::time::Duration;

use agents::{parse, Spec, Team};
use teamtree_drivers::baxter::{BaxterConfig, BaxterDds, BaxterRobot, Side};
use teamtree_drivers::emulator::{Emulator, EmulatorConfig};
use teamtree_drivers::netns::isolate;
use teamtree_kinematics::ArmKinematics;
use teamtree_tree::FlatTree;

const TEA_TREE: &str = "(((PLACE cup)AND(PLACE teapot))THEN((PLACE apple)AND(PLACE burger)))";

fn example(name: &str) -> String {
    format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn dds(domain: u16) -> BaxterDds {
    BaxterDds {
        domain_id: domain,
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
    }
}

fn emulator(domain: u16, gripper_miss: bool) -> Emulator {
    Emulator::spawn(EmulatorConfig {
        dds: dds(domain),
        enabled: true,
        gripper_miss,
        ..EmulatorConfig::default()
    })
    .expect("emulator")
}

fn arm_spec(name: &str, side: &str, tree: &str, world: &str, domain: u16, team: &str) -> Spec {
    Spec {
        name: name.into(),
        prefix: vec![],
        args: [
            "--robot", "baxter", "--arm", side, "--tree", tree, "--world", world, "--domain",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([domain.to_string()])
        .chain(
            [
                "--only-network",
                "127.0.0.1",
                "--team",
                team,
                "--max-time",
                "150",
                "--linger",
                "2",
            ]
            .iter()
            .map(|s| s.to_string()),
        )
        .collect(),
    }
}

/// The objects agent `i` finished, in order.
fn finished_by(team: &Team, i: usize) -> Vec<String> {
    team.lines_of(i)
        .filter_map(|l| parse(l, &team.names[i]))
        .filter_map(|(_, rest)| rest.strip_prefix("finished PLACE "))
        .map(|o| o.to_string())
        .collect()
}

/// The distances (mm) of every release from its target, as the agents printed them.
fn release_errors_mm(team: &Team) -> Vec<f64> {
    team.lines
        .iter()
        .filter_map(|l| {
            let (_, rest) = l.text.split_once(" released the ")?;
            let mm = rest
                .rsplit_once(" (")?
                .1
                .strip_suffix(" mm from its target)")?;
            mm.parse().ok()
        })
        .collect()
}

/// Where the gripper tip of `side` is by forward kinematics of the measured joints (base frame).
fn tip(robot: &BaxterRobot, side: Side) -> [f64; 3] {
    let kin = ArmKinematics::from_model(&teamtree_urdf::baxter(), side.chain()).expect("chain");
    let st = robot.state();
    let q: Vec<f64> = kin
        .joint_names()
        .iter()
        .map(|j| {
            st.joints
                .get(j)
                .map(|v| v.0)
                .expect("joint state of every arm joint")
        })
        .collect();
    let p = kin.fk(&q).expect("fk").translation.vector;
    [p.x, p.y, p.z]
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    teamtree_hal::distance(a, b)
}

#[test]
fn two_baxter_arms_complete_the_tea_table_over_ros2() {
    if !isolate("two_baxter_arms_complete_the_tea_table_over_ros2") {
        return;
    }
    let domain = 61;
    let emu = emulator(domain, false);
    let observer = BaxterRobot::connect(BaxterConfig {
        dds: dds(domain),
        node_name: "test_observer".into(),
        ..BaxterConfig::default()
    })
    .expect("observer");
    observer
        .wait_for_robot(Duration::from_secs(20))
        .expect("emulator publishes");
    let world = example("tea_table.world.yaml");
    let mut team = Team::start(&[
        arm_spec("left", "left", TEA_TREE, &world, domain, "left,right"),
        arm_spec("right", "right", TEA_TREE, &world, domain, "left,right"),
    ]);
    let codes = team.finish(Duration::from_secs(200));
    team.dump();
    assert_eq!(codes, vec![Some(0), Some(0)], "both arms finish the task");
    let tree = Arc::new(FlatTree::new(
        &teamtree_tree::load(TEA_TREE, "<test>").expect("tree"),
    ));
    let violations = agents::violations(&team, &tree, true);
    assert!(violations.is_empty(), "{violations:?}");
    let counts = agents::finished_counts(&team);
    assert_eq!(counts.len(), 4, "every behavior finished: {counts:?}");
    assert!(counts.values().all(|who| who.len() == 1), "{counts:?}");
    let errors = release_errors_mm(&team);
    assert_eq!(errors.len(), 4, "one release line per PLACE");
    assert!(errors.iter().all(|e| *e < 10.0), "releases {errors:?} mm");
    // The final joint states: each arm at the retreat above the last object it placed.
    std::thread::sleep(Duration::from_millis(300));
    let w = teamtree_executor::StaticWorld::load(&world).expect("world");
    let targets = w.targets();
    let base = teamtree_hal::World::base_from_world(&w);
    for (i, side) in [(0, Side::Left), (1, Side::Right)] {
        let done = finished_by(&team, i);
        let Some(last) = done.last() else { continue };
        let t = targets[last];
        let lift = teamtree_executor::GRASP_LIFT
            + teamtree_kinematics::PickPlaceConfig::default().retreat_distance;
        let want = base.apply([t[0], t[1], t[2] + lift]);
        let got = tip(&observer, side);
        assert!(
            dist(got, want) < 0.01,
            "{side} gripper at {got:?}, its last IK target {want:?}"
        );
    }
    let stats = emu.stop().expect("emulator stats");
    for (i, side) in ["left", "right"].iter().enumerate() {
        let placed = finished_by(&team, i).len();
        let l = &stats.limbs[i];
        println!(
            "{side}: placed {placed}, {} commands applied, {} gripper commands",
            l.applied,
            stats.grippers[i].handled.len()
        );
        assert_eq!(l.out_of_limits, 0, "{side}: no command outside the limits");
        // The robot as a lab finds it: each agent set its limb's speed ratio and command
        // timeout, and calibrated and configured its gripper before the first motion.
        assert_eq!(l.speed_ratio, Some(0.3), "{side} speed ratio");
        assert_eq!(l.command_timeout, Some(0.2), "{side} command timeout");
        let g = &stats.grippers[i];
        let first: Vec<&str> = g.handled.iter().take(2).map(|(c, _)| c.as_str()).collect();
        assert_eq!(first, ["calibrate", "configure"], "{side} gripper prepared");
        assert!(g.refused.is_empty(), "{side}: no gripper command ignored");
        if placed > 0 {
            assert!(
                l.applied > 100 * placed as u64,
                "{side}: trajectories streamed"
            );
            // open + grip + open per PLACE, each answered by sequence number.
            assert!(
                stats.grippers[i].handled.len() >= 3 * placed,
                "{side} gripper"
            );
        }
    }
}

/// HOLD, HANDOVER and PICK on the robot: one arm holds the frame while the other places the leg
/// and hands the brace to a person's hand (where the world file says it is held out); once
/// both are done the holding arm sets the frame down, and then an arm picks the cup up and keeps
/// it. Every behavior once, in the tree's order, each a joint trajectory the emulator executes.
#[test]
fn hold_handover_and_pick_run_on_baxter_over_ros2() {
    if !isolate("hold_handover_and_pick_run_on_baxter_over_ros2") {
        return;
    }
    let domain = 64;
    let emu = emulator(domain, false);
    let observer = BaxterRobot::connect(BaxterConfig {
        dds: dds(domain),
        node_name: "test_observer".into(),
        ..BaxterConfig::default()
    })
    .expect("observer");
    observer
        .wait_for_robot(Duration::from_secs(20))
        .expect("emulator publishes");
    let dir = std::env::temp_dir().join(format!("teamtree-hold-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let world = dir.join("hold.world.yaml");
    let hand = [0.15, -0.30, 0.12];
    std::fs::write(
        &world,
        format!(
            "table_in_base: [0.65, 0.0, -0.20]\nobjects:\n  \
             - {{ name: frame, at: [0.0, 0.30, 0.04] }}\n  \
             - {{ name: leg, at: [0.05, -0.30, 0.04], target: [-0.10, -0.15, 0.04] }}\n  \
             - {{ name: brace, at: [0.0, -0.20, 0.04] }}\n  \
             - {{ name: cup, at: [0.05, 0.12, 0.04] }}\n\
             hands:\n  - {{ name: human1, at: {hand:?} }}\n"
        ),
    )
    .expect("world file");
    let world = world.to_string_lossy().to_string();
    const TREE: &str = "(((HOLD frame)WHILE((PLACE leg)THEN(HANDOVER brace)))THEN(PICK cup))";
    let mut team = Team::start(&[
        arm_spec("left", "left", TREE, &world, domain, "left,right"),
        arm_spec("right", "right", TREE, &world, domain, "left,right"),
    ]);
    let codes = team.finish(Duration::from_secs(200));
    team.dump();
    assert_eq!(codes, vec![Some(0), Some(0)], "both arms finish the task");
    let tree = Arc::new(FlatTree::new(
        &teamtree_tree::load(TREE, "<test>").expect("tree"),
    ));
    let violations = agents::violations(&team, &tree, true);
    assert!(violations.is_empty(), "{violations:?}");
    let counts = agents::finished_counts(&team);
    assert_eq!(counts.len(), 4, "every behavior finished: {counts:?}");
    assert!(counts.values().all(|who| who.len() == 1), "{counts:?}");
    // One arm held the frame the whole time the other worked, and let go only after the brace
    // was handed over.
    let holder = &counts["HOLD frame"][0];
    assert_ne!(holder, &counts["PLACE leg"][0], "{counts:?}");
    assert_ne!(holder, &counts["HANDOVER brace"][0], "{counts:?}");
    // When the test read each line (the agents' own clocks differ).
    let at = |what: &str| {
        team.lines
            .iter()
            .find(|l| l.text.contains(what))
            .map(|l| l.at)
            .unwrap_or_else(|| panic!("no line '{what}'"))
    };
    assert!(
        !team.lines.iter().any(|l| l.text.contains(" while on ")),
        "a behavior started before the HOLD's let-go was over"
    );
    let handed = at("finished HANDOVER brace");
    assert!(
        at("released HOLD frame") >= handed,
        "the frame was let go before the brace was handed over"
    );
    // The brace was let go at the hand.
    let brace = team
        .lines
        .iter()
        .find(|l| l.text.contains("released the brace at"))
        .expect("a release line for the brace");
    let mm: f64 = brace
        .text
        .rsplit_once(" (")
        .and_then(|(_, r)| r.strip_suffix(" mm from its target)"))
        .and_then(|m| m.parse().ok())
        .expect("a distance");
    assert!(mm < 10.0, "the brace let go {mm} mm from the hand");
    // The cup is in the picking arm's closed fingers, lifted above where it stood.
    std::thread::sleep(Duration::from_millis(300));
    let picker = &counts["PICK cup"][0];
    let side = if picker == "left" {
        Side::Left
    } else {
        Side::Right
    };
    let st = observer.state();
    let g = st.grippers[usize::from(side == Side::Right)]
        .as_ref()
        .expect("gripper state");
    assert!(
        g.gripping == 1 && g.position < 50.0,
        "{picker} gripper: {g:?}"
    );
    let w = teamtree_executor::StaticWorld::load(&world).expect("world");
    let base = teamtree_hal::World::base_from_world(&w);
    let cup = base.apply([0.05, 0.12, 0.04]);
    let tip = tip(&observer, side);
    assert!(
        tip[2] > cup[2] + 0.05
            && ((tip[0] - cup[0]).powi(2) + (tip[1] - cup[1]).powi(2)).sqrt() < 0.02,
        "{picker} gripper at {tip:?}, the cup stood at {cup:?}"
    );
    let stats = emu.stop().expect("emulator stats");
    for (i, side) in ["left", "right"].iter().enumerate() {
        assert_eq!(
            stats.limbs[i].out_of_limits, 0,
            "{side}: no command outside the limits"
        );
        assert!(
            stats.grippers[i].refused.is_empty(),
            "{side}: no gripper command ignored"
        );
    }
}

#[test]
fn an_object_out_of_one_arms_reach_goes_to_the_other_arm() {
    if !isolate("an_object_out_of_one_arms_reach_goes_to_the_other_arm") {
        return;
    }
    let domain = 62;
    let _emu = emulator(domain, false);
    let dir = std::env::temp_dir().join(format!("teamtree-reach-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    // The cup stands on the left arm's side (it is the nearer arm and claims it) but goes far
    // to the right, past what the left arm reaches.
    let world = dir.join("reach.world.yaml");
    std::fs::write(
        &world,
        "table_in_base: [0.65, 0.0, -0.20]\nobjects:\n  - { name: cup, at: [0.0, 0.10, 0.04], target: [-0.05, -0.75, 0.04] }\n",
    )
    .expect("world file");
    let world = world.to_string_lossy().to_string();
    // The left arm starts first, so that it is the one that claims (whoever's loop runs first
    // claims; the right arm's connect could otherwise win the race). With the roster, its claim
    // waits for the right arm's acknowledgement, so the right arm is up when the left one starts.
    let mut team = Team::start(&[arm_spec(
        "left",
        "left",
        "(PLACE cup)",
        &world,
        domain,
        "left,right",
    )]);
    let claimed = team.wait_for(Duration::from_secs(30), |l| {
        l.text.contains("left claimed PLACE cup")
    });
    assert!(claimed.is_some(), "the left arm claims the cup");
    team.spawn(&arm_spec(
        "right",
        "right",
        "(PLACE cup)",
        &world,
        domain,
        "left,right",
    ));
    let codes = team.finish(Duration::from_secs(120));
    team.dump();
    assert_eq!(codes, vec![Some(0), Some(0)]);
    let left: Vec<&str> = team.lines_of(0).collect();
    assert!(
        left.iter()
            .any(|l| l.contains("leaves the cup to the team")),
        "the left arm gives the cup up"
    );
    assert!(
        !team.lines.iter().any(|l| l.text.contains(" say \"")),
        "no question is asked"
    );
    assert_eq!(
        finished_by(&team, 1),
        vec!["cup".to_string()],
        "the right arm places it"
    );
}

#[test]
fn a_missed_grip_opens_the_fault_dialogue_on_the_agents_speech() {
    if !isolate("a_missed_grip_opens_the_fault_dialogue_on_the_agents_speech") {
        return;
    }
    let domain = 63;
    let _emu = emulator(domain, true);
    let world = example("tea_table.world.yaml");
    let mut spec = arm_spec("left", "left", "(PLACE cup)", &world, domain, "left");
    spec.args
        .extend(["--answer-timeout".to_string(), "2".to_string()]);
    // The tree holds only the cup; the world file must name no other object.
    let dir = std::env::temp_dir().join(format!("teamtree-miss-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let w = dir.join("cup.world.yaml");
    std::fs::write(
        &w,
        "table_in_base: [0.65, 0.0, -0.20]\nobjects:\n  - { name: cup, at: [0.0, 0.30, 0.04], target: [-0.10, 0.15, 0.04] }\n",
    )
    .expect("world file");
    let pos = spec
        .args
        .iter()
        .position(|a| a == "--world")
        .expect("world arg")
        + 1;
    spec.args[pos] = w.to_string_lossy().to_string();
    let mut team = Team::start(&[spec]);
    let asked = team.wait_for(Duration::from_secs(60), |l| {
        l.text
            .contains("say \"I missed the cup. Can we try again?\"")
    });
    team.kill(0);
    team.dump();
    assert!(asked.is_some(), "the robot asks about the missed cup");
    assert!(
        team.lines_of(0).any(|l| l.contains("fault on PLACE cup")),
        "the fault is reported from the gripper's signal"
    );
}

#[test]
fn bad_input_exits_2_and_nothing_reaches_the_robot() {
    if !isolate("bad_input_exits_2_and_nothing_reaches_the_robot") {
        return;
    }
    let domain = 64;
    let emu = emulator(domain, false);
    let world = example("tea_table.world.yaml");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_teamtree"))
            .args(["agent", "--name", "left", "--robot", "baxter"])
            .args([
                "--domain",
                &domain.to_string(),
                "--only-network",
                "127.0.0.1",
            ])
            .args(args)
            .output()
            .expect("run the agent");
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let cases: [(&[&str], &str); 4] = [
        (
            &["--arm", "middle", "--tree", TEA_TREE, "--world", &world],
            "unknown arm side 'middle'",
        ),
        (
            &["--arm", "left", "--tree", "(PLACE cup)", "--world", &world],
            "object 'apple' is not in the tree",
        ),
        (
            &[
                "--arm",
                "left",
                "--tree",
                "((PLACE cup)AND(POUR teapot)AND(PLACE apple)AND(PLACE burger))",
                "--world",
                &world,
            ],
            "POUR teapot: I cannot pour the teapot with the left arm",
        ),
        (
            &["--tree", TEA_TREE, "--world", &world],
            "--robot baxter needs --arm",
        ),
    ];
    for (args, want) in cases {
        let (code, err) = run(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: '{err}' should say '{want}'");
    }
    let stats = emu.stop().expect("stats");
    assert_eq!(stats.limbs[0].commands + stats.limbs[1].commands, 0);
    assert!(stats.grippers.iter().all(|g| g.handled.is_empty()));
}
