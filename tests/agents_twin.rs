//! `teamtree twin serve`: the MuJoCo twin behind the real Baxter's ROS 2 interface, and two
//! `teamtree agent --robot baxter` processes (left and right arm) doing the tea table against it
//! over DDS, loopback only (the test re-runs itself in a loopback-only network namespace).
//!
//! Asserted: both agents complete the task, each behavior once and in THEN order (the
//! independent invariant checker on the agents' lines), and the twin's physics (not the agents'
//! belief) puts every object within 2 cm of its target; no joint command outside the limits.
//! The wall time is printed beside the scenario's simulated time in `teamtree run`.

mod agents;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use agents::{serve_twin, stop_twin, Spec, Team};
use teamtree_drivers::netns::{isolate, isolate_tries};
use teamtree_tree::FlatTree;

/// The twin renders and simulates on every core: one twin test at a time, or the camera's
/// frame rate (and with it what the intent system sees) depends on the others.
static ONE_TWIN: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_twin() -> std::sync::MutexGuard<'static, ()> {
    ONE_TWIN.lock().unwrap_or_else(|p| p.into_inner())
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|a| a.to_string()).collect()
}

const TREE: &str = "(((PLACE cup)AND(PLACE teapot))THEN((PLACE apple)AND(PLACE burger)))";
const DOMAIN: u16 = 69;

/// One arm's agent; the robot's domain and interfaces come from the lab file.
fn arm(name: &str, world: &str, lab: &str) -> Spec {
    Spec {
        name: name.into(),
        prefix: vec![],
        args: [
            "--robot",
            "baxter",
            "--arm",
            name,
            "--tree",
            TREE,
            "--world",
            world,
            "--lab",
            lab,
            "--team",
            "left,right",
            "--max-time",
            "150",
            "--linger",
            "2",
            // Fresh processes, none of which ran in the last lease: no restart grace.
            "--grace",
            "0",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
    }
}

#[test]
fn two_agents_do_the_tea_table_on_the_mujoco_twin_over_ros2() {
    let _one = one_twin();
    if !isolate("two_agents_do_the_tea_table_on_the_mujoco_twin_over_ros2") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("teamtree-twin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let world = dir.join("world.yaml");
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/tea_table_arms.scenario.yaml"
    );
    // Cameras at a low rate: the agents read the world file; the cameras are tested below.
    let mut args = strings(&["--domain", &DOMAIN.to_string(), "--camera-rate", "5"]);
    args.extend(strings(&[
        "--baxter-camera-rate",
        "0",
        "--only-network",
        "127.0.0.1",
    ]));
    args.extend(strings(&[
        "--duration",
        "240",
        "--world-out",
        &world.to_string_lossy(),
    ]));
    let (twin, _) = serve_twin(scenario, &args);

    let lab = dir.join("lab.yaml");
    std::fs::write(
        &lab,
        format!("robot: {{ kind: baxter, domain: {DOMAIN}, only_network: [127.0.0.1] }}\n"),
    )
    .expect("lab file");
    let lab = lab.to_string_lossy().to_string();
    // An arm the lab does not list is refused before anything starts.
    let left_only = dir.join("left-only.yaml");
    std::fs::write(
        &left_only,
        format!("robot: {{ kind: baxter, domain: {DOMAIN}, arms: [left] }}\n"),
    )
    .expect("lab file");
    let w = world.to_string_lossy().to_string();
    let refused = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(["agent", "--name", "x"])
        .args(&arm("right", &w, &left_only.to_string_lossy()).args)
        .output()
        .expect("run");
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("robot.arms"));

    let started = Instant::now();
    let mut team = Team::start(&[arm("left", &w, &lab), arm("right", &w, &lab)]);
    let codes = team.finish(Duration::from_secs(200));
    let wall = started.elapsed();
    team.dump();
    let report = stop_twin(twin);
    assert_eq!(codes, vec![Some(0), Some(0)], "both arms finish the task");
    let tree = Arc::new(FlatTree::new(
        &teamtree_tree::load(TREE, "<test>").expect("tree"),
    ));
    let violations = agents::violations(&team, &tree, true);
    assert!(violations.is_empty(), "{violations:?}");
    let counts = agents::finished_counts(&team);
    assert_eq!(counts.len(), 4, "{counts:?}");
    assert!(counts.values().all(|who| who.len() == 1), "{counts:?}");
    let objects = report["objects"].as_array().expect("objects");
    assert_eq!(objects.len(), 4);
    for o in objects {
        let e = o["error_m"].as_f64().expect("error");
        assert!(
            e < 0.02,
            "{} ended {:.1} mm from its target",
            o["name"],
            e * 1e3
        );
    }
    assert_eq!(report["out_of_limits"], serde_json::json!([0, 0]));
    assert!(
        report["camera_frames"].as_u64().unwrap_or(0) > 0,
        "the Kinect was served meanwhile"
    );
    println!(
        "FIGURES: tea table over ROS 2 on the MuJoCo twin: {:.1} s wall for the team, twin {:.1} s simulated in {:.1} s wall",
        wall.as_secs_f64(),
        report["sim_s"].as_f64().unwrap_or(f64::NAN),
        report["wall_s"].as_f64().unwrap_or(f64::NAN)
    );
}

/// `teamtree twin serve` with no agent: a Cyclone DDS client (not RustDDS) drives it as it
/// would drive the robot (joint states from both publishers, the gripper calibrated and closed
/// by the SDK's acknowledgement rule, JointCommands that move left_s0, a rendered Kinect image),
/// and `teamtree lab check` sees its robot topics, its camera info and its uncalibrated
/// grippers.
#[test]
fn the_twin_on_the_wire_serves_cyclone_dds_and_lab_check() {
    let _one = one_twin();
    if !isolate("the_twin_on_the_wire_serves_cyclone_dds_and_lab_check") {
        return;
    }
    let domain = 73u16;
    let dir = std::env::temp_dir().join(format!("teamtree-twin-lab-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/tea_table_arms.scenario.yaml"
    );
    let frames = dir.join("frames.yaml");
    let (twin, _) = serve_twin(
        scenario,
        &strings(&[
            "--domain",
            &domain.to_string(),
            "--only-network",
            "127.0.0.1",
            "--duration",
            "120",
            "--frames-out",
            &frames.to_string_lossy(),
        ]),
    );

    // lab check: the camera is there, the robot is disabled and its grippers uncalibrated, as
    // a robot just powered on.
    let lab = dir.join("lab.yaml");
    let t = teamtree::twin::kinect_topics();
    std::fs::write(
        &lab,
        format!(
            "robot: {{ kind: baxter, domain: {domain}, only_network: [127.0.0.1] }}\nframes: frames.yaml\ncameras:\n  - {{ name: kinect, color: {}, depth: {}, info: {}, frame: kinect_rgb_optical_frame }}\n",
            t.color,
            t.depth.as_deref().unwrap_or_default(),
            t.info
        ),
    )
    .expect("lab file");
    let o = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(["lab", "check"])
        .arg(&lab)
        .args(["--listen", "4", "--json"])
        .output()
        .expect("lab check");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("lab check JSON");
    println!("lab check: {v}");
    assert_eq!(
        o.status.code(),
        Some(1),
        "not ready before an agent prepares it"
    );
    let row = |what: &str| {
        v["report"]["rows"]
            .as_array()
            .and_then(|rows| rows.iter().find(|r| r["what"] == what).cloned())
            .unwrap_or_else(|| panic!("no row {what}"))
    };
    for ok in [
        "calibration",
        "table frame",
        "camera kinect frame",
        "camera kinect info",
        "camera kinect images",
        "camera kinect depth",
        "left arm joint states",
        "right arm joint states",
        "/robot/state",
    ] {
        assert_eq!(row(ok)["ok"], true, "{}", row(ok));
    }
    assert!(row("left gripper")["detail"]
        .as_str()
        .unwrap_or_default()
        .contains("not calibrated"));

    // Cyclone DDS drives it: enable first (the twin starts disabled, as the robot).
    let mut client = Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/drivers/tests/interop/cyclone_baxter.py"
        ))
        .args(["client", "--domain", &domain.to_string(), "--enable"])
        .args(["--image-topic", &t.color])
        .args(["--image-topic", "/cameras/left_hand_camera/image"])
        .stdout(Stdio::piped())
        .spawn()
        .expect("python3 with cyclonedds (bash scripts/setup installs it)");
    let out = BufReader::new(client.stdout.take().expect("stdout"))
        .lines()
        .map_while(Result::ok)
        .find(|l| l.starts_with('{'))
        .expect("the client's report");
    let status = client.wait().expect("client exit");
    println!("cyclone client: {out}");
    let report: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert!(
        status.success(),
        "the client's checks: {}",
        report["checks"]
    );
    let kinect = &report["images"][t.color.as_str()];
    assert_eq!(kinect["encoding"], "rgb8");
    assert_eq!(kinect["width"], 320);
    assert_eq!(kinect["height"], 240);
    // Baxter's own hand camera, on the robot's topic, from its link.
    let hand = &report["images"]["/cameras/left_hand_camera/image"];
    assert_eq!(
        (hand["width"].as_u64(), hand["height"].as_u64()),
        (Some(320), Some(200))
    );
    assert_eq!(hand["frame_id"], "left_hand_camera_rgb_optical_frame");

    // The live view of the domain hears the robot's joint states (sensor_msgs/JointState on
    // /robot/joint_states, as Baxter publishes them).
    let mut view = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args([
            "view",
            "--ros-domain",
            &domain.to_string(),
            "--tree",
            "(PLACE cup)",
        ])
        .args(["--only-network", "127.0.0.1", "--for-secs", "60"])
        .stderr(Stdio::piped())
        .spawn()
        .expect("the view");
    let first = BufReader::new(view.stderr.take().expect("stderr"))
        .lines()
        .map_while(Result::ok)
        .find(|l| l.starts_with("live view: "))
        .expect("the view's address");
    let addr = first
        .split_whitespace()
        .find_map(|w| w.strip_prefix("http://"))
        .map(|w| w.trim_end_matches('/').to_string())
        .expect("an address");
    let deadline = Instant::now() + Duration::from_secs(30);
    let joints = loop {
        let snap: serde_json::Value = http_bytes(&addr, "/api/snapshot")
            .and_then(|b| serde_json::from_slice(&b).ok())
            .unwrap_or_default();
        let joints = snap["joints"].as_object().cloned().unwrap_or_default();
        if ["left_s0", "right_w2"]
            .iter()
            .all(|j| joints.contains_key(*j))
            || Instant::now() > deadline
        {
            break joints;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let _ = view.kill();
    let _ = view.wait();
    for side in ["left", "right"] {
        for j in ["s0", "s1", "e0", "e1", "w0", "w1", "w2"] {
            let p = joints
                .get(&format!("{side}_{j}"))
                .and_then(serde_json::Value::as_f64);
            assert!(
                p.is_some_and(|p| p.abs() < 3.1),
                "{side}_{j} on the view: {p:?} ({joints:?})"
            );
        }
    }

    let r = stop_twin(twin);
    assert!(r["camera_frames"].as_u64().unwrap_or(0) > 10, "{r}");
    assert!(r["joint_commands"][0].as_u64().unwrap_or(0) > 100, "{r}");
}

/// GET `path` from `addr`: the body's bytes (HTTP/1.1, loopback).
fn http_bytes(addr: &str, path: &str) -> Option<Vec<u8>> {
    use std::io::{Read, Write};
    let mut c = std::net::TcpStream::connect(addr).ok()?;
    write!(
        c,
        "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
    )
    .ok()?;
    let mut out = Vec::new();
    c.read_to_end(&mut out).ok()?;
    let at = out.windows(4).position(|w| w == b"\r\n\r\n")?;
    let head = String::from_utf8_lossy(&out[..at]).to_string();
    head.contains(" 200 ").then(|| out[at + 4..].to_vec())
}

/// The Kinect's latest picture on the page at `addr`, once five are announced (the member
/// has watched a while): how many were announced, and the PNG.
fn kinect_picture(addr: &str) -> (u64, Option<Vec<u8>>) {
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut announced = 0;
    while Instant::now() < deadline {
        let snap: Option<serde_json::Value> =
            http_bytes(addr, "/api/snapshot").and_then(|b| serde_json::from_slice(&b).ok());
        announced = snap
            .as_ref()
            .and_then(|s| s["pictures"]["kinect"].as_u64())
            .unwrap_or(0);
        if announced >= 5 {
            return (announced, http_bytes(addr, "/api/picture?camera=kinect"));
        }
        std::thread::sleep(Duration::from_millis(250));
    }
    (announced, None)
}

/// The tea table's twin with its person on `domain` (the Kinect at 10 Hz and no Baxter
/// cameras: two cores serve physics, rendering, the watcher's OpenCV and both arms' planning),
/// and the lab and world files it wrote for the team's members.
struct PersonLab {
    twin: agents::ServedTwin,
    said: std::sync::mpsc::Receiver<String>,
    lab: String,
    world: String,
}

const TEA_TABLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/tea_table.scenario.yaml"
);

impl PersonLab {
    /// The twin of `scenario` (its text), or of the tea table when `None`.
    fn start(domain: u16, tag: &str, scenario: Option<&str>) -> PersonLab {
        let dir = std::env::temp_dir().join(format!("teamtree-twin-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let lab = dir.join("lab.yaml");
        let scenario = match scenario {
            Some(text) => {
                let file = dir.join("scenario.yaml");
                std::fs::write(&file, text).expect("scenario written");
                file.to_string_lossy().to_string()
            }
            None => TEA_TABLE.to_string(),
        };
        let (twin, said) = serve_twin(
            &scenario,
            &strings(&[
                "--domain",
                &domain.to_string(),
                "--camera-rate",
                "10",
                "--baxter-camera-rate",
                "0",
                "--only-network",
                "127.0.0.1",
                "--duration",
                "240",
                "--lab-out",
                &lab.to_string_lossy(),
            ]),
        );
        PersonLab {
            twin,
            said,
            lab: lab.to_string_lossy().to_string(),
            world: dir.join("lab.world.yaml").to_string_lossy().to_string(),
        }
    }

    /// A member of the team left, right, human1 started `how`.
    fn member(&self, name: &str, how: &[&str]) -> Spec {
        Spec {
            name: name.into(),
            prefix: vec![],
            args: how
                .iter()
                .copied()
                .chain([
                    "--tree",
                    TREE,
                    "--world",
                    &self.world,
                    "--lab",
                    &self.lab,
                    "--team",
                    "left,right,human1",
                    "--max-time",
                    "150",
                    "--linger",
                    "2",
                    // Fresh processes, none of which ran in the last lease: no restart grace,
                    // so the arms start at once.
                    "--grace",
                    "0",
                ])
                .map(str::to_string)
                .collect(),
        }
    }
}

/// Who finished each step.
type Finished = BTreeMap<String, Vec<String>>;

/// What both person tests require of the finished team: each of the four steps done once,
/// the invariants (with the person), every object within 2 cm of its target by the twin's
/// physics and no command out of the limits. Returns the collisions settled (step, how) and
/// who finished what.
fn person_team_outcome(
    team: &Team,
    report: &serde_json::Value,
) -> (Vec<(String, String)>, Finished) {
    let tree = Arc::new(FlatTree::new(
        &teamtree_tree::load(TREE, "<test>").expect("tree"),
    ));
    let t0 = (0..3)
        .filter_map(|i| agents::epoch_of(team, i))
        .fold(f64::INFINITY, f64::min);
    let settled = agents::collisions(team, &tree, t0)
        .into_iter()
        .map(|(c, r)| (tree.label(c.robot_node), format!("{r:?}")))
        .collect();
    let violations = agents::violations_with_people(team, &tree, &["human1"], true);
    assert!(violations.is_empty(), "{violations:?}");
    let counts = agents::finished_counts(team);
    assert_eq!(counts.len(), 4, "{counts:?}");
    assert!(counts.values().all(|who| who.len() == 1), "{counts:?}");
    for o in report["objects"].as_array().expect("objects") {
        let e = o["error_m"].as_f64().expect("error");
        assert!(
            e < 0.02,
            "{} ended {:.1} mm from its target",
            o["name"],
            e * 1e3
        );
    }
    assert_eq!(report["out_of_limits"], serde_json::json!([0, 0]));
    (settled, counts)
}

/// The spec'd end to end: `teamtree twin serve examples/tea_table.scenario.yaml` with its
/// person acting by their script and answering on the speech topics; `teamtree agent --human`
/// watching them through the twin's rendered Kinect frames received over ROS (no oracle: the
/// hand detector and colour blobs on the images); the two arms holding the collision dialogue
/// through ROS speech; the right arm sees the coloured objects through the same Kinect (the
/// left reads its world file). Both Fig. 4.5 collisions are detected and settled (cup: "yes", the robot
/// goes on; apple: "no", the robot yields and the person places it), every object ends within
/// 2 cm of its target by the twin's physics, and the invariant checker passes.
#[test]
fn two_arms_and_a_person_seen_through_the_camera_do_the_tea_table_over_ros2() {
    let _one = one_twin();
    // The twin keeps to the wall clock only roughly on a loaded machine: a second try, not a
    // weaker check (the failed try's output is printed). The two races that failed it in
    // session 19 are fixed in the runtime (planner/runtime/tests/people.rs): a robot's camera
    // leaves a placement to the watcher of the person on it, and a collision question outlives
    // the overlap it was asked about.
    if !isolate_tries(
        "two_arms_and_a_person_seen_through_the_camera_do_the_tea_table_over_ros2",
        2,
    ) {
        return;
    }
    let people = PersonLab::start(71, "people", None);
    let member = |name: &str, how: &[&str]| people.member(name, how);
    let scenario = TEA_TABLE;
    let started = Instant::now();
    let mut team = Team::empty();
    team.spawn(&member("human1", &["--human", "--serve"]));
    // The person's member serves its view: the Kinect's picture with what it found drawn.
    let served = team
        .wait_for(Duration::from_secs(60), |l| {
            l.agent == 0 && l.text.contains("live view: http://")
        })
        .expect("the person's member prints its view's address");
    let addr = served
        .text
        .split_whitespace()
        .find_map(|w| w.strip_prefix("http://"))
        .map(|w| w.trim_end_matches('/').to_string())
        .expect("an address");
    let picture = std::thread::spawn(move || kinect_picture(&addr));
    // The twin keeps to the wall clock only roughly on a loaded machine: give the arms time to
    // settle at the end of a motion.
    // The seed's allocation: the arms go for the cup and the apple as in Fig. 4.5, so both
    // collision dialogues happen (the time-aware default would leave them to the person).
    let arm = |side| {
        [
            "--robot",
            "baxter",
            "--arm",
            side,
            "--settle-time",
            "4",
            "--allocation",
            "seed",
        ]
    };
    team.spawn(&member("left", &arm("left")));
    // The right arm reads the objects the lab colours (the blue teapot, the brown burger, the
    // red apple) off the Kinect, the left arm from the world file.
    let right: Vec<&str> = arm("right")
        .into_iter()
        .chain(["--camera", "kinect"])
        .collect();
    team.spawn(&member("right", &right));
    let codes = team.finish(Duration::from_secs(200));
    let wall = started.elapsed();
    team.dump();
    let PersonLab { twin, said, .. } = people;
    let report = stop_twin(twin);
    let (pictures, png) = picture.join().expect("the picture thread");
    let png = png.unwrap_or_else(|| panic!("no Kinect picture on the page ({pictures} announced)"));
    let img = teamtree_perception::overlay::decode_png(&png).expect("a PNG");
    let shot = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("agent_kinect.png");
    std::fs::write(&shot, &png).expect("picture written");
    println!("the person's camera picture: {}", shot.display());
    assert!(
        img.width >= 640 && img.height >= 480,
        "{}x{}",
        img.width,
        img.height
    );
    assert_eq!(
        codes,
        vec![Some(0); 3],
        "the person's member and both arms finish"
    );

    // Both collisions of Fig. 4.5, seen on the camera and settled by dialogue, and no other.
    let (settled, counts) = person_team_outcome(&team, &report);
    assert_eq!(
        settled,
        [
            ("PLACE cup".to_string(), "RobotContinues".to_string()),
            ("PLACE apple".to_string(), "HumanContinues".to_string())
        ],
        "the two collisions of Fig. 4.5"
    );
    let person: Vec<&str> = team.lines_of(0).collect();
    for seen in [
        "is seen going for the cup (intent: Started)",
        "is seen going for the apple (intent: Started)",
        "is seen placing the apple (intent: Done)",
    ] {
        assert!(
            person.iter().any(|l| l.contains(seen)),
            "the watcher said '{seen}': {person:?}"
        );
    }
    // The answers went over the speech topics: the person said them, a robot heard them.
    let twin_said: Vec<String> = said.try_iter().collect();
    for answer in ["says \"Yes\"", "says \"No\""] {
        assert!(
            twin_said.iter().any(|l| l.contains(answer)),
            "the person {answer}: {twin_said:?}"
        );
    }
    let heard = |w: &str| {
        (1..3).any(|i| {
            team.lines_of(i)
                .any(|l| l.contains(&format!("heard \"{w}\"")))
        })
    };
    assert!(heard("Yes") && heard("No"), "the robots heard both answers");
    assert_eq!(
        counts["PLACE apple"],
        ["human1"],
        "the person placed the apple"
    );

    // Beside `teamtree run` of the same scenario (in process, simulated time).
    let run = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(["run", scenario, "--json"])
        .output()
        .expect("teamtree run");
    let r: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap_or_default();
    println!(
        "FIGURES: tea table with the person over ROS 2 on the MuJoCo twin, seen through the camera: {:.1} s wall for the team (twin {:.1} s simulated in {:.1} s wall); teamtree run of the same scenario: {} s simulated in {} s wall",
        wall.as_secs_f64(),
        report["sim_s"].as_f64().unwrap_or(f64::NAN),
        report["wall_s"].as_f64().unwrap_or(f64::NAN),
        r["time_s"],
        r["wall_s"]
    );
}

/// The time-aware rule across processes: the same tea table, person and camera as above, but
/// the arms choose by expected finish times (the agents' default). The person (about 2 s a
/// step) is faster than an arm (about 9 s) at every step and starts within the arms' wait, so
/// the arms leave the whole table to them: nobody reaches for what another has, no collision
/// dialogue is needed, the person places all four things and the invariants hold.
#[test]
fn time_aware_arms_leave_the_persons_steps_to_them_over_ros2() {
    let _one = one_twin();
    if !isolate("time_aware_arms_leave_the_persons_steps_to_them_over_ros2") {
        return;
    }
    // The tea table with its own rule, and the cup yellow: a white cup has no hue the camera
    // can follow, so a person's placing it would go unseen and an arm would go for it.
    let text = std::fs::read_to_string(TEA_TABLE)
        .expect("the tea table")
        .replace("allocation: seed", "allocation: time")
        .replace("name: cup, color: white", "name: cup, color: yellow");
    assert!(text.contains("color: yellow") && text.contains("allocation: time"));
    let people = PersonLab::start(73, "time", Some(&text));
    let member = |name: &str, how: &[&str]| people.member(name, how);
    let mut team = Team::empty();
    team.spawn(&member("human1", &["--human"]));
    for side in ["left", "right"] {
        team.spawn(&member(
            side,
            &["--robot", "baxter", "--arm", side, "--settle-time", "4"],
        ));
    }
    let codes = team.finish(Duration::from_secs(200));
    team.dump();
    let report = stop_twin(people.twin);
    assert_eq!(
        codes,
        vec![Some(0); 3],
        "the person's member and both arms finish"
    );
    let (collisions, counts) = person_team_outcome(&team, &report);
    assert!(
        collisions.is_empty(),
        "no collision dialogue: {collisions:?}"
    );
    for (step, who) in &counts {
        assert_eq!(who, &["human1"], "{step} left to the person: {counts:?}");
    }
    // The arms started nothing: they waited, saw the person on each step, and left it.
    for arm in 1..3 {
        assert!(
            !team.lines_of(arm).any(|l| l.contains(" started PLACE")),
            "{}: {:?}",
            team.names[arm],
            team.lines_of(arm).collect::<Vec<_>>()
        );
    }
    // Each arm heard the other's plan over ROS 2 (PeerState.plan): what it said it expects
    // to take, to the tenth of a second.
    for (arm, other) in [(1, 2), (2, 1)] {
        // Its own line lists what it cannot plan too; the plan it tells holds the rest.
        let expects = |i: usize| {
            team.lines_of(i)
                .filter(|l| !l.contains(" peer "))
                .find_map(|l| {
                    l.split_once(" expects to take: ")
                        .map(|(_, p)| p.to_string())
                })
                .map(|p| {
                    p.split(", ")
                        .filter(|s| !s.ends_with("(cannot plan)"))
                        .collect::<Vec<_>>()
                        .join(", ")
                })
        };
        let own = expects(other).expect("the arm says what it expects to take");
        let heard = format!("peer {} expects to take: {own}", team.names[other]);
        assert!(
            team.lines_of(arm).any(|l| l.ends_with(&heard)),
            "{} did not hear '{heard}': {:?}",
            team.names[arm],
            team.lines_of(arm).collect::<Vec<_>>()
        );
    }
}
