//! The `teamtree` command line, end to end: what a user types and what they get back.

use std::process::{Command, Output};

/// A fresh folder for one test's files: the system's temporary folder, `tag`, this process.
fn scratch_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("{tag}-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("cannot make {}: {e}", dir.display());
    }
    dir
}

/// Run `teamtree` and require exit 0 (its standard error in the failure message).
fn succeeded(args: &[&str]) -> Output {
    let o = teamtree(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn teamtree(args: &[&str]) -> Output {
    match Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
    {
        Ok(o) => o,
        Err(e) => panic!("cannot run teamtree: {e}"),
    }
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn json(o: &Output) -> serde_json::Value {
    match serde_json::from_slice(&o.stdout) {
        Ok(v) => v,
        Err(e) => panic!("not JSON ({e}): {}", stdout(o)),
    }
}

#[test]
fn check_prints_the_canonical_form_and_a_summary() {
    let o = teamtree(&["check", "((Place Cup)THEN((Place Tea)AND(Place Sugar)))"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(stdout(&o), "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))\n3 behaviors, 2 goal nodes (1 THEN, 1 AND), depth 3\n");
}

#[test]
fn check_reads_yaml_files_and_draws() {
    let o = succeeded(&["check", "examples/tabletop.yaml", "--draw"]);
    let out = stdout(&o);
    assert!(out.starts_with("(((PLACE blue_leg)AND(PLACE green_leg))THEN((PLACE yellow_bar)AND(PLACE pink_bar))THEN((PLACE orange_top)OR(PLACE purple_top)))\n"), "{out}");
    assert!(out.contains("└── OR\n"), "{out}");
}

#[test]
fn check_rejects_bad_trees_with_the_position_and_exit_2() {
    let o = teamtree(&["check", "((PLACE a)THEN(PLACE b)))"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr).trim(),
        "error: <argument>:1:25: ')' has no matching '('"
    );
    let o = teamtree(&["check", "no_such_file.yaml"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn simulate_json_reports_every_behavior_once_in_order() {
    let o = succeeded(&[
        "simulate",
        "examples/tea_table.tree",
        "--agents",
        "robot1,robot2",
        "--json",
        "--seed",
        "3",
    ]);
    let v = json(&o);
    assert_eq!(v["completed"], true);
    assert_eq!(v["violations"].as_array().map(Vec::len), Some(0));
    let b = v["behaviors"].as_array().cloned().unwrap_or_default();
    let mut nodes: Vec<&str> = b.iter().filter_map(|x| x["node"].as_str()).collect();
    nodes.sort();
    assert_eq!(
        nodes,
        ["PLACE apple", "PLACE burger", "PLACE cup", "PLACE teapot"]
    );
    let end_of = |n: &str| {
        b.iter()
            .find(|x| x["node"] == n)
            .and_then(|x| x["end"].as_f64())
            .unwrap_or(f64::NAN)
    };
    let start_of = |n: &str| {
        b.iter()
            .find(|x| x["node"] == n)
            .and_then(|x| x["start"].as_f64())
            .unwrap_or(f64::NAN)
    };
    let first = end_of("PLACE cup").max(end_of("PLACE teapot"));
    assert!(
        start_of("PLACE apple") >= first && start_of("PLACE burger") >= first,
        "THEN order: {b:?}"
    );
    // Same seed, same run.
    let again = teamtree(&[
        "simulate",
        "examples/tea_table.tree",
        "--agents",
        "robot1,robot2",
        "--json",
        "--seed",
        "3",
    ]);
    assert_eq!(stdout(&o), stdout(&again));
}

#[test]
fn simulate_with_a_person_and_a_timing_diagram() {
    let dir = scratch_dir("teamtree-cli");
    let svg = dir.join("timeline.svg");
    let svg_s = svg.to_string_lossy().to_string();
    let o = teamtree(&[
        "simulate",
        "examples/tea_table.tree",
        "--agents",
        "robot1,human1",
        "--notice",
        "0",
        "--dialogue",
        "keep-it",
        "--svg",
        &svg_s,
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        stdout(&o),
        String::from_utf8_lossy(&o.stderr)
    );
    let out = stdout(&o);
    assert!(out.contains("completed in"), "{out}");
    assert!(out.contains("invariants: all hold"), "{out}");
    let drawing = std::fs::read_to_string(&svg).unwrap_or_default();
    assert!(
        drawing.starts_with("<svg") && drawing.contains(">robot1<") && drawing.contains(">human1<")
    );
    assert_eq!(
        drawing.matches(">PLACE apple<").count(),
        2,
        "one row per behavior in each agent's panel"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_rejects_bad_options_clearly() {
    let o = teamtree(&["simulate", "examples/tea_table.tree", "--loss", "1.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--loss 1.5 must be within 0..1"));
    let o = teamtree(&["simulate", "examples/tea_table.tree", "--kill", "robot9@2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot kill 'robot9'"));
}

/// `teamtree learn DEMOS --confirm --agents robot1,robot2 --questions N` with `answers` typed.
fn learn_asking(demos: &str, questions: &str, answers: &str) -> Output {
    use std::io::Write;
    let mut child = match Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args([
            "learn",
            demos,
            "--confirm",
            "--agents",
            "robot1,robot2",
            "--questions",
            questions,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => panic!("cannot run teamtree: {e}"),
    };
    if let Some(mut stdin) = child.stdin.take() {
        let _ = stdin.write_all(answers.as_bytes());
    }
    match child.wait_with_output() {
        Ok(o) => o,
        Err(e) => panic!("teamtree did not finish: {e}"),
    }
}

#[test]
fn two_mistaken_demonstrations_are_asked_about_in_turn() {
    // a THEN b THEN c THEN d THEN e, shown six times, twice with a mistake: each "yes" leaves
    // one out and the next suspect is asked about; then the chain is what the robot shows.
    let dir = scratch_dir("teamtree-cli-suspects");
    let demos = dir.join("demos.yaml");
    std::fs::write(
        &demos,
        "good:\n  - [a, b, c, d, e]\n  - [c, b, a, d, e]\n  - [a, b, c, d, e]\n  - [a, b, c, d, e]\n  - [a, b, e, d, c]\n  - [a, b, c, d, e]\nbad: []\n",
    )
    .expect("demos file");
    let o = learn_asking(&demos.to_string_lossy(), "2", "yes\nyes\nyes\n");
    let out = stdout(&o);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let asked: Vec<&str> = out
        .lines()
        .filter_map(|l| l.strip_prefix("robot: Was this demonstration a mistake: "))
        .collect();
    assert_eq!(asked.len(), 2, "{out}");
    let mut asked: Vec<String> = asked
        .iter()
        .map(|q| q.replace("? Please answer \"Yes\" or \"No\".", ""))
        .collect();
    asked.sort();
    assert_eq!(asked, ["a, b, e, d, c", "c, b, a, d, e"], "{out}");
    let chain = "(((((PLACE a)THEN(PLACE b))THEN(PLACE c))THEN(PLACE d))THEN(PLACE e))";
    assert!(
        out.contains(&format!("{chain}\nrobot: Is this the task you showed me?")),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn learn_confirm_then_execute_runs_the_confirmed_tree_or_learns_again() {
    let run_asking = |questions: &str, answers: &str| {
        learn_asking("examples/fig6_2_demos.yaml", questions, answers)
    };
    // The seed's plain confirmation first.
    let run_with = |answers: &str| run_asking("0", answers);
    let truth = "((((PLACE blue_leg)AND(PLACE green_leg))THEN((PLACE yellow_bar)AND(PLACE pink_bar)))THEN((PLACE orange_top)OR(PLACE purple_top)))";
    let o = run_with("yes\n");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        stdout(&o),
        String::from_utf8_lossy(&o.stderr)
    );
    let out = stdout(&o);
    assert!(
        out.contains(&format!("{truth}\nrobot: Is this the task you showed me?")),
        "{out}"
    );
    assert!(
        out.contains("robot: Alright, let's do it.") && out.contains("invariants: all hold"),
        "{out}"
    );
    // "No" learns again (another method, the next seed) before anything runs.
    let o = run_with("no\nyes\n");
    let out = stdout(&o);
    assert_eq!(
        out.matches("robot: Is this the task you showed me?")
            .count(),
        2,
        "{out}"
    );
    assert!(out.contains("learned (seed-ga, seed 1)"), "{out}");
    // No answer at all: nothing runs, exit 2.
    let o = run_with("");
    assert_eq!(o.status.code(), Some(2));
    assert!(!stdout(&o).contains("Alright"));
    // What the demonstrations leave open is asked first: whether the only demonstration with
    // the yellow bar before the pink one was a mistake, then an order the truth forbids and a
    // tree one change away allows (a top before the last bar). "No" to both keeps the truth,
    // confirmed and run.
    let o = run_asking("2", "no\nno\nyes\n");
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("robot: Was this demonstration a mistake: blue_leg, green_leg, yellow_bar, pink_bar, orange_top?"),
        "{out}"
    );
    assert_eq!(
        out.matches("robot: May I also do it in this order: ")
            .count(),
        1,
        "{out}"
    );
    assert!(
        out.contains(&format!("{truth}\nrobot: Is this the task you showed me?")),
        "{out}"
    );
    // "Yes, a mistake": without it the bars are learned in one order, another tree.
    let o = run_asking("1", "yes\nyes\n");
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    let learned_again = out
        .lines()
        .rev()
        .find(|l| l.starts_with("(("))
        .unwrap_or_default();
    assert_ne!(learned_again, truth, "{out}");
}

/// `learn` says what the demonstrations leave open: Fig. 6.2's three good demonstrations fit
/// two trees one change away as well (the top with the legs and bars in any order around it;
/// the legs and the bars interleaved), and which order would tell them apart.
#[test]
fn learn_says_which_trees_the_demonstrations_cannot_tell_apart() {
    let o = teamtree(&["learn", "examples/fig6_2_demos.yaml", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["alternatives"], 2, "{v}");
    assert_eq!(v["alternatives_within_two_changes"], 2, "{v}");
    let q = v["question"].as_array().expect("a question");
    assert_eq!(q.len(), 5, "{v}");
    // The first demonstration is the only one with the yellow bar first: without it the
    // others fit a tree half as wide.
    assert_eq!(v["suspect"]["index"], 0, "{v}");
    assert_eq!(v["suspect"]["narrower"], 2.0, "{v}");
    let text = stdout(&teamtree(&["learn", "examples/fig6_2_demos.yaml"]));
    assert!(
        text.contains("2 other tree(s) one change away fit"),
        "{text}"
    );
    assert!(
        text.contains("good demonstration 1 looks like a mistake"),
        "{text}"
    );
}

#[test]
fn run_records_dialogue_turns_and_object_status_in_the_bag() {
    let dir = scratch_dir("teamtree-cli-bag");
    let bag = dir.join("tea_table.mcap");
    let bag_s = bag.to_string_lossy().to_string();
    let o = teamtree(&[
        "run",
        "examples/tea_table.scenario.yaml",
        "--record",
        &bag_s,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let info_out = teamtree(&["bag", "info", &bag_s]);
    assert!(
        info_out.status.success(),
        "{}",
        String::from_utf8_lossy(&info_out.stderr)
    );
    let info = stdout(&info_out);
    let count = |topic: &str, ty: &str| -> usize {
        let line = info
            .lines()
            .find(|l| l.split_whitespace().nth(1) == Some(topic))
            .unwrap_or_else(|| panic!("no channel {topic} in\n{info}"));
        assert_eq!(line.split_whitespace().nth(2), Some(ty), "{line}");
        line.split_whitespace()
            .nth(3)
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no count in {line}"))
    };
    // Fig. 4.5's two collisions, three turns each: question, answer, reply.
    assert_eq!(count("/teamtree/dialogue", "teamtree_msgs/DialogueTurn"), 6);
    assert!(count("/teamtree/object_status", "teamtree_msgs/ObjectStatus") > 10);
    assert_eq!(
        count(
            "/teamtree/left/joint_trajectory",
            "trajectory_msgs/JointTrajectory"
        ),
        count(
            "/teamtree/left/joint_command",
            "baxter_core_msgs/JointCommand"
        )
    );
    assert!(count("/teamtree/objects/cup/pose", "geometry_msgs/PoseStamped") > 100);
    // Every progress line, collisions included.
    assert!(count("/teamtree/events", "teamtree_msgs/RunEvent") > 20);
    assert!(count("/teamtree/left/joint_states", "sensor_msgs/JointState") > 100);
    assert!(info.contains("(0 malformed)"), "{info}");
    // What Foxglove needs to show the robot: the URDF, the frames, Baxter's joint topic.
    assert_eq!(count("/robot_description", "std_msgs/String"), 1);
    assert_eq!(count("/tf_static", "tf2_msgs/TFMessage"), 1);
    assert!(count("/tf", "tf2_msgs/TFMessage") > 200);
    assert!(count("/robot/joint_states", "sensor_msgs/JointState") > 200);
    the_frames_put_the_gripper_where_its_joint_states_do(&bag);
    the_frames_decode_with_the_ros2_python_reader(&bag);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The left gripper's pose from the bag's /tf_static and latest /tf is forward kinematics of
/// the last left joint state.
fn the_frames_put_the_gripper_where_its_joint_states_do(bag: &std::path::Path) {
    use teamtree_drivers::bag::read_bag;
    use teamtree_drivers::msg::MsgRegistry;
    use teamtree_drivers::types::{JointState, RosMessage, TfMessage};
    use teamtree_kinematics::nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
    let reg = MsgRegistry::builtin().expect("definitions");
    let (scan, messages) = read_bag(bag).expect("read");
    let topic = |id: u16| scan.channels.get(&id).map(|c| c.topic.as_str());
    let mut latest: std::collections::BTreeMap<String, (String, Isometry3<f64>)> =
        Default::default();
    let mut last_left: Option<JointState> = None;
    for m in &messages {
        match topic(m.channel_id) {
            Some("/tf") | Some("/tf_static") => {
                for t in TfMessage::from_payload(&reg, &m.data)
                    .expect("tf")
                    .transforms
                {
                    let (v, r) = (t.transform.translation, t.transform.rotation);
                    let pose = Isometry3::from_parts(
                        Translation3::new(v.x, v.y, v.z),
                        UnitQuaternion::from_quaternion(Quaternion::new(r.w, r.x, r.y, r.z)),
                    );
                    latest.insert(t.child_frame_id, (t.header.frame_id, pose));
                }
            }
            Some("/teamtree/left/joint_states") => {
                last_left = Some(JointState::from_payload(&reg, &m.data).expect("joints"));
            }
            _ => {}
        }
    }
    let mut at = "left_gripper".to_string();
    let mut pose = Isometry3::identity();
    while at != "base" {
        let (parent, p) = latest
            .get(&at)
            .unwrap_or_else(|| panic!("no transform to {at}"));
        pose = p * pose;
        at = parent.clone();
    }
    let js = last_left.expect("a left joint state");
    let arm =
        teamtree_kinematics::ArmKinematics::from_model(&teamtree_urdf::baxter(), "left_gripper")
            .expect("arm");
    let q: Vec<f64> = arm
        .joint_names()
        .iter()
        .map(|n| js.position[js.name.iter().position(|x| x == n).expect("joint")])
        .collect();
    let fk = arm.fk(&q).expect("fk");
    assert!(
        (fk.translation.vector - pose.translation.vector).norm() < 1e-6,
        "{fk} vs {pose}"
    );
    assert!(latest.contains_key("cup") && latest.contains_key("table"));
}

/// The Python ROS 2 MCAP reader (mcap-ros2-support, what Foxglove's and rosbag2's tooling use)
/// decodes the frames and the URDF.
fn the_frames_decode_with_the_ros2_python_reader(bag: &std::path::Path) {
    let script = r#"
import sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
frames, tf, description = set(), 0, ""
with open(sys.argv[1], "rb") as f:
    for schema, channel, message, ros in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/tf", "/tf_static", "/robot_description"]):
        if channel.topic == "/robot_description":
            description = ros.data
        else:
            tf += 1
            frames.update(t.child_frame_id for t in ros.transforms)
print(tf, "left_gripper" in frames, "right_gripper" in frames, "cup" in frames, "<robot" in description)
"#;
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(bag)
        .output()
        .expect("python3 must be installed for this test");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let words: Vec<&str> = text.split_whitespace().collect();
    assert!(
        words
            .first()
            .and_then(|n| n.parse::<usize>().ok())
            .is_some_and(|n| n > 200),
        "{text}"
    );
    assert_eq!(&words[1..], ["True", "True", "True", "True"], "{text}");
}

#[test]
fn demo_captures_the_fig_6_2_demonstrations_on_the_twin() {
    let dir = scratch_dir("teamtree-cli-demo");
    let out = dir.join("demos.yaml");
    let out_s = out.to_string_lossy().to_string();
    let o = teamtree(&[
        "demo",
        "examples/tabletop_demo.scenario.yaml",
        "--script",
        "examples/tabletop_demo.script.yaml",
        "--out",
        &out_s,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout(&o).contains("1 skipped"), "{}", stdout(&o));
    let lines = |text: &str| -> Vec<String> {
        text.lines()
            .map(str::trim_end)
            .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
            .map(str::to_string)
            .collect()
    };
    let got = std::fs::read_to_string(&out).expect("written");
    let want = std::fs::read_to_string("examples/fig6_2_demos.yaml").expect("example");
    assert_eq!(lines(&got), lines(&want));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `bench tick|team|perception|intent|scenarios --json`: one JSON document each, with the
/// fields their `--help` lists.
#[test]
fn benches_speak_json() {
    let json = |args: &[&str]| -> serde_json::Value {
        let o = teamtree(args);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_str(&stdout(&o))
            .unwrap_or_else(|e| panic!("{args:?}: {e}\n{}", stdout(&o)))
    };
    let tick = json(&[
        "bench", "tick", "--sizes", "10,20", "--ticks", "5", "--json",
    ]);
    let sizes = tick["sizes"].as_array().expect("sizes");
    assert_eq!(sizes.len(), 2, "{tick}");
    for (row, n) in sizes.iter().zip([10, 20]) {
        assert_eq!(row["behaviors"], n);
        for k in [
            "tick_mean_us",
            "tick_median_us",
            "pass_mean_us",
            "pass_median_us",
        ] {
            assert!(row[k].as_f64().is_some_and(|v| v > 0.0), "{k}: {row}");
        }
    }
    let ik = json(&["bench", "ik", "--samples", "20", "--no-timing", "--json"]);
    let arms = ik["ik"].as_array().expect("ik");
    assert_eq!(arms.len(), 2, "Baxter's two arms: {ik}");
    for a in arms {
        assert_eq!(a["samples"], 20);
        assert!(
            a["success_percent"].as_f64().is_some_and(|p| p > 50.0),
            "{a}"
        );
    }
    let team = json(&[
        "bench",
        "team",
        "--behaviors",
        "20",
        "--agents",
        "2,3",
        "--json",
    ]);
    let runs = team["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 2, "{team}");
    for (run, n) in runs.iter().zip([2, 3]) {
        assert_eq!(run["agents"], n);
        assert_eq!(run["completed"], true, "{run}");
        assert_eq!(run["violations"], 0, "{run}");
        assert!(run["published"].as_u64().is_some_and(|p| p > 0), "{run}");
    }
    let perception = json(&[
        "bench",
        "perception",
        "--sizes",
        "64x64",
        "--frames",
        "2",
        "--json",
    ]);
    let pipelines = perception["pipelines"].as_array().expect("pipelines");
    assert!(!pipelines.is_empty(), "{perception}");
    for p in pipelines {
        assert_eq!(
            (p["width"].as_u64(), p["height"].as_u64()),
            (Some(64), Some(64))
        );
        assert!(p["median_ms"].as_f64().is_some_and(|v| v >= 0.0), "{p}");
    }
    let intent = json(&[
        "bench",
        "intent",
        "--noise",
        "0,0.01",
        "--reaches",
        "5",
        "--json",
    ]);
    let runs = intent["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 2, "{intent}");
    for r in runs {
        let parts = ["correct", "wrong", "none"].map(|k| r[k].as_u64().unwrap_or(99));
        assert_eq!(parts.iter().sum::<u64>(), 5, "{r}");
    }
    let scenarios = json(&[
        "bench",
        "scenarios",
        "examples/tea_table.scenario.yaml",
        "--json",
    ]);
    let rows = scenarios["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 1, "{scenarios}");
    let row = &rows[0];
    assert_eq!(row["scenario"], "tea_table");
    assert_eq!(
        (
            row["backend"].as_str(),
            row["camera"].as_str(),
            row["policy"].as_str()
        ),
        (Some("kinematic"), Some("oracle"), Some("scenario"))
    );
    for k in ["team", "robots_alone", "people_alone"] {
        assert_eq!(row[k]["completed"], true, "{k}: {row}");
        assert!(
            row[k]["time_s"].as_f64().is_some_and(|t| t > 0.0),
            "{k}: {row}"
        );
    }
    let best = row["best_s"].as_f64().expect("best");
    let team_s = row["team"]["time_s"].as_f64().expect("team");
    let efficiency = row["efficiency"].as_f64().expect("efficiency");
    assert!((efficiency - best / team_s).abs() < 1e-9, "{row}");
    // The speed-ups: the fastest run alone over the team, and over the best schedule.
    let alone = ["robots_alone", "people_alone"]
        .map(|k| row[k]["time_s"].as_f64().unwrap_or(f64::INFINITY))
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let speedup = row["speedup"].as_f64().expect("speedup");
    let best_speedup = row["best_speedup"].as_f64().expect("best_speedup");
    assert!((speedup - alone / team_s).abs() < 1e-9, "{row}");
    assert!((best_speedup - alone / best).abs() < 1e-9, "{row}");
    assert!(row["idle_s"]["left"].as_f64().is_some(), "{row}");
}

#[test]
fn bench_render_reports_each_phase_and_refuses_bad_sizes() {
    let o = teamtree(&[
        "bench",
        "render",
        "--sizes",
        "64x48",
        "--frames",
        "2",
        "--quality",
        "fast,mujoco",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines: Vec<serde_json::Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    assert_eq!(lines.len(), 2, "one line per quality");
    for (l, q) in lines.iter().zip(["fast", "mujoco"]) {
        assert_eq!(
            (l["width"].as_u64(), l["height"].as_u64()),
            (Some(64), Some(48))
        );
        assert_eq!(l["quality"], q);
        let total = l["ms_per_frame"].as_f64().expect("ms");
        let parts: f64 = ["sync_ms", "draw_read_ms", "convert_ms"]
            .iter()
            .map(|k| l[*k].as_f64().expect("phase"))
            .sum();
        assert!(total > 0.0 && parts > 0.0 && parts <= total * 1.01, "{l}");
    }
    let o = teamtree(&["bench", "render", "--sizes", "64by48"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected WIDTHxHEIGHT"));
}

#[test]
fn output_into_a_closed_pipe_ends_quietly() {
    use std::io::{BufRead, BufReader};
    use std::os::unix::process::ExitStatusExt;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_teamtree"))
        // On the MuJoCo twin the run takes seconds, so most lines come after the pipe closes.
        .args(["run", "examples/tea_table.scenario.yaml"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("teamtree");
    {
        // Read one line, then close the pipe: as `teamtree run ... | head -1`.
        let mut out = BufReader::new(child.stdout.take().expect("stdout"));
        let mut line = String::new();
        out.read_line(&mut line).expect("a first line");
        assert!(!line.is_empty());
    }
    let o = child.wait_with_output().expect("exit");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        o.status.signal(),
        Some(13),
        "ended by SIGPIPE: {:?}",
        o.status
    );
}

/// `teamtree agent --human`: what it needs is checked before anything connects, and each
/// refusal names what is missing (exit 2).
#[test]
fn a_watched_person_is_refused_until_the_lab_can_watch_them() {
    let dir = scratch_dir("teamtree-human-cli");
    let frames = dir.join("frames.yaml");
    std::fs::write(
        &frames,
        "root: base\nframes:\n  - { name: table, parent: base, translation: [0.65, 0, -0.2] }\n  - { name: kinect_rgb_optical_frame, parent: table, translation: [0.9, 0, 0.8] }\n",
    )
    .expect("frames");
    let lab = |extra: &str| {
        let p = dir.join(format!("lab{}.yaml", extra.len()));
        std::fs::write(
            &p,
            format!(
                "robot: {{ kind: baxter, domain: 0 }}\nframes: {}\ncameras:\n  - {{ name: kinect, color: /k/rgb, depth: /k/depth, info: /k/info }}\n{extra}",
                frames.display()
            ),
        )
        .expect("lab");
        p.to_string_lossy().to_string()
    };
    let base = [
        "agent",
        "--name",
        "bob",
        "--human",
        "--tree",
        "examples/tea_table.tree",
        "--world",
        "examples/tea_table.world.yaml",
    ];
    let refused = |extra: &[&str], says: &str| {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        let o = teamtree(&args);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?} should say '{says}': {err}");
    };
    refused(&[], "--lab");
    refused(&["--robot", "baxter"], "drives no robot");
    let only_alice = lab("people: [alice]\n");
    refused(&["--lab", &only_alice], "people: does not list 'bob'");
    let no_such = lab("people: [bob]\nobjects:\n  - { name: spoon, color: [0, 0, 255] }\n");
    refused(
        &["--lab", &no_such],
        "object 'spoon' is not in the world file",
    );
    let ok_lab = lab("people: [bob]\n");
    refused(&["--lab", &ok_lab, "--camera", "head"], "no camera 'head'");
}

#[test]
fn calibrate_solves_files_prints_the_board_and_refuses_half_given_live_runs() {
    let dir = scratch_dir("teamtree-cli-calibrate");
    let frames = dir.join("frames.yaml");
    let table = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/calibration/table.yaml"
    );
    let o = teamtree(&[
        "calibrate",
        "table",
        table,
        "--frames",
        &frames.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let written = teamtree_kinematics::FrameTree::load(&frames).expect("frames written");
    let record = written.calibration("table").expect("dated and described");
    assert_eq!(record.method, "table plane fit");
    assert_eq!(
        record.views, 12,
        "the points of examples/calibration/table.yaml"
    );

    // The same as one JSON document.
    let o = teamtree(&[
        "calibrate",
        "table",
        table,
        "--frames",
        &frames.to_string_lossy(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON document");
    assert_eq!(v["frame"], "table");
    assert_eq!(v["method"], "table plane fit");
    assert_eq!(v["views"], 12);
    assert_eq!(v["reprojection_px"], serde_json::Value::Null);
    assert_eq!(v["written"], frames.to_string_lossy().as_ref());
    let rotation: Vec<f64> = serde_json::from_value(v["rotation_xyzw"].clone()).expect("xyzw");
    let norm: f64 = rotation.iter().map(|x| x * x).sum();
    assert!((norm - 1.0).abs() < 1e-9, "{rotation:?}");

    let png = dir.join("board.png");
    let o = teamtree(&["calibrate", "board", "--out", &png.to_string_lossy()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&png).expect("png");
    assert_eq!(&bytes[1..4], b"PNG");
    assert!(stdout(&o).contains("520 x 400 mm"), "{}", stdout(&o));

    for (args, says) in [
        (vec!["calibrate", "table"], "--touch"),
        (vec!["calibrate", "table", "--touch"], "--lab LAB.yaml"),
        (
            vec!["calibrate", "camera", "--camera", "kinect"],
            "--lab LAB.yaml",
        ),
        (
            vec!["calibrate", "camera", table, "--camera", "kinect"],
            "not both",
        ),
    ] {
        let o = teamtree(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Exit codes: 2 for what the user gave (a missing scenario, an address the rules refuse),
/// 3 for what the machine could not do (a bag on a disk path that does not exist, a port that
/// is taken); the help says which is which.
#[test]
fn bad_input_exits_2_and_a_runtime_failure_3() {
    let help = stdout(&teamtree(&["--help"]));
    assert!(help.contains("Exit codes: 0 done; 1 "), "{help}");
    let o = teamtree(&["run", "examples/no_such.scenario.yaml"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = teamtree(&[
        "run",
        "examples/tea_table.scenario.yaml",
        "--backend",
        "kinematic",
        "--serve",
        "0.0.0.0:0",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("--serve-remote"));
    let o = teamtree(&[
        "run",
        "examples/tea_table.scenario.yaml",
        "--backend",
        "kinematic",
        "--record",
        "/nonexistent-teamtree-dir/run.mcap",
    ]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A frames file without the frame a calibration hangs from is the input's mistake.
    let dir = scratch_dir("teamtree-cli-codes");
    let frames = dir.join("frames.yaml");
    let frames = frames.to_string_lossy();
    let table_only = teamtree(&[
        "calibrate",
        "table",
        "examples/calibration/table.yaml",
        "--frames",
        &frames,
    ]);
    assert_eq!(
        table_only.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&table_only.stderr)
    );
    let o = teamtree(&[
        "calibrate",
        "camera",
        "examples/calibration/camera_on_arm.yaml",
        "--frames",
        &frames,
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("has no frame 'left_hand' to hang 'camera' from"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    // A file that cannot be written is the machine's failure in the other commands too.
    let nowhere = "/nonexistent-teamtree-dir/out";
    let table = "examples/calibration/table.yaml";
    for (args, what) in [
        (
            vec!["calibrate", "table", table, "--frames", nowhere],
            "calibrate into a missing folder",
        ),
        (
            vec![
                "bag",
                "bench",
                "--joint-states",
                "10",
                "--images",
                "1",
                "--output",
                nowhere,
            ],
            "bag bench into a missing folder",
        ),
        (
            vec![
                "simulate",
                "examples/tea_table.tree",
                "--agents",
                "robot1,human1",
                "--svg",
                nowhere,
            ],
            "simulate's timeline into a missing folder",
        ),
        (
            vec![
                "learn",
                "examples/fig6_2_demos.yaml",
                "--as-skill",
                "tabletop",
                "--skills-file",
                nowhere,
            ],
            "learn --as-skill into a missing folder",
        ),
    ] {
        let o = teamtree(&args);
        assert_eq!(
            o.status.code(),
            Some(3),
            "{what}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // And what was given stays 2: a missing observation file, a missing bag, a bad option.
    for args in [
        vec!["calibrate", "table", "/nonexistent-teamtree-dir/obs.yaml"],
        vec![
            "simulate",
            "examples/tea_table.tree",
            "--agents",
            "robot1",
            "--loss",
            "2",
        ],
        vec!["bench", "view", "--agents", "0"],
        vec!["bench", "peer-latency", "--role", "nobody"],
    ] {
        let o = teamtree(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let o = teamtree(&["bag", "info", "/nonexistent-teamtree-dir/x.mcap"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let taken = std::net::TcpListener::bind("127.0.0.1:0").expect("a port");
    let addr = taken.local_addr().expect("addr").to_string();
    let o = teamtree(&[
        "run",
        "examples/tea_table.scenario.yaml",
        "--backend",
        "kinematic",
        "--serve",
        &addr,
    ]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `check --json` and `bag info --json` print one document with the documented fields.
#[test]
fn check_and_bag_info_speak_json() {
    let o = teamtree(&[
        "check",
        "((Place Cup)THEN((Place Tea)AND(Place Sugar)))",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let v = json(&o);
    assert_eq!(
        v["canonical"],
        "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))"
    );
    assert_eq!(
        v["behaviors"],
        serde_json::json!(["PLACE cup", "PLACE tea", "PLACE sugar"])
    );
    assert_eq!(v["goals"], serde_json::json!({"AND": 1, "THEN": 1}));
    assert_eq!(v["depth"], 3);
    assert_eq!(v["hash"].as_str().map(str::len), Some(16));
    let dir = scratch_dir("teamtree-cli-json");
    let bag = dir.join("run.mcap");
    let bag_arg = bag.to_string_lossy().to_string();
    succeeded(&[
        "run",
        "examples/tea_table.scenario.yaml",
        "--backend",
        "kinematic",
        "--json",
        "--record",
        &bag_arg,
    ]);
    let o = teamtree(&["bag", "info", &bag_arg, "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let v = json(&o);
    assert_eq!(v["profile"], "ros2");
    assert_eq!(v["complete"], true);
    assert_eq!(v["malformed"], 0);
    assert!(v["messages"].as_u64().is_some_and(|n| n > 100), "{v}");
    let topics: Vec<&str> = v["channels"]
        .as_object()
        .expect("channels")
        .values()
        .filter_map(|c| c["topic"].as_str())
        .collect();
    assert!(topics.contains(&"/teamtree/peer_state"), "{topics:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `ask --json`: the chosen skill, the ranking and the refinement dialogue as one document; a
/// request with no known word is bad input (exit 2, said on stderr).
#[test]
fn ask_speaks_json_and_refuses_unknown_words_with_2() {
    let o = succeeded(&["ask", "I am thirsty", "--answers", "yes,no", "--json"]);
    let v = json(&o);
    assert_eq!(v["chosen"]["skill"], "tea making", "{v}");
    assert!(v["ranking"].as_array().is_some_and(|r| r.len() >= 2), "{v}");
    let d = &v["dialogue"];
    assert_eq!(d["outcome"], "run", "{d}");
    assert_eq!(d["dropped"], serde_json::json!(["sugar"]));
    assert_eq!(d["tree"], "((PLACE cup)THEN(PLACE tea))");
    assert_eq!(d["turns"][0]["speaker"], "robot");
    assert_eq!(v["method"], "fused");
    assert!(
        v["ranking"][0]["embedding"]["score"].as_f64().is_some(),
        "{v}"
    );
    let o = teamtree(&["ask", "xyzzy qwerty", "--method", "seed"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("no word of"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A request no skill fits: the robot says so and asks (exit 1, the task not started).
#[test]
fn ask_says_when_no_skill_fits() {
    let o = teamtree(&[
        "ask",
        "I am cold",
        "--skills",
        "examples/skills-kitchen.yaml",
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout(&o).contains("robot: Sorry, I don't know how to help with \"I am cold\"."),
        "{}",
        stdout(&o)
    );
    let o = teamtree(&[
        "ask",
        "I am cold",
        "--skills",
        "examples/skills-kitchen.yaml",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let v = json(&o);
    assert!(v["chosen"].is_null(), "{v}");
    assert!(
        v["no_fit"]["score"].as_f64() < v["no_fit"]["threshold"].as_f64(),
        "{v}"
    );
}

/// `learn --json`, once and against a truth: the documented fields, parsed.
#[test]
fn learn_speaks_json() {
    let o = succeeded(&["learn", "examples/fig6_2_demos.yaml", "--json"]);
    let v = json(&o);
    assert_eq!(v["good_accepted"], v["good"], "{v}");
    assert!(
        v["tree"].as_str().is_some_and(|t| t.starts_with('(')),
        "{v}"
    );
    let o = succeeded(&[
        "learn",
        "examples/fig6_2_demos.yaml",
        "--truth",
        "examples/fig6_2_truth.tree",
        "--runs",
        "3",
        "--json",
    ]);
    let v = json(&o);
    assert_eq!(v["runs"], 3);
    let correct = v["correct"].as_u64().expect("correct");
    let wrong = v["wrong"].as_array().map_or(0, Vec::len) as u64;
    assert_eq!(correct + wrong, 3, "{v}");
}

#[test]
fn learn_with_the_labs_random_numbers_repeats_the_labs_twenty_seeds() {
    // The lab's unmodified program learned Fig. 6.2's truth in 17 of seeds 0..20 on this
    // machine (issue 17); under its own generators the port makes the same runs.
    let o = succeeded(&[
        "learn",
        "examples/fig6_2_demos.yaml",
        "--method",
        "seed-ga",
        "--lab-random",
        "--truth",
        "examples/fig6_2_truth.tree",
        "--runs",
        "20",
        "--json",
    ]);
    let v = json(&o);
    assert_eq!(v["correct"], 17, "{v}");
    let wrong: Vec<u64> = v["wrong"]
        .as_array()
        .map(|w| w.iter().filter_map(|r| r["seed"].as_u64()).collect())
        .unwrap_or_default();
    assert_eq!(wrong, [8, 9, 11], "{v}");
}

/// Demonstrations captured on the twin become a new skill (`learn --as-skill`); asked for in
/// words nobody wrote into it, `ask` chooses it, and a scenario whose request says the same
/// runs it to the end.
#[test]
fn demonstrations_become_a_skill_that_is_asked_for_and_runs() {
    let dir = scratch_dir("teamtree-cli-as-skill");
    let path = |name: &str| dir.join(name).to_string_lossy().to_string();
    let o = teamtree(&[
        "demo",
        "examples/tabletop_demo.scenario.yaml",
        "--script",
        "examples/tabletop_demo.script.yaml",
        "--out",
        &path("demos.yaml"),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::copy("examples/skills-home.yaml", dir.join("skills.yaml")).expect("copy skills");
    let demos = path("demos.yaml");
    let learn = |extra: &[&str]| {
        let mut a = vec![
            "learn",
            &demos,
            "--as-skill",
            "tabletop assembly",
            "--words",
            "the tabletop",
            "--description",
            "assemble the small table from its two legs, two bars and a top",
            "--skills-file",
        ];
        let file = path("skills.yaml");
        a.push(&file);
        a.extend_from_slice(extra);
        teamtree(&a)
    };
    let o = learn(&["--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = json(&o);
    assert_eq!(v["skill_added"]["name"], "tabletop assembly", "{v}");
    assert_eq!(v["language_size"], 8, "{v}");
    // A second time the name is taken: refused, and the file keeps both its old skills and the
    // new one.
    let o = learn(&[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("already has a skill named"));
    let text = std::fs::read_to_string(dir.join("skills.yaml")).expect("skills");
    assert!(text.contains("# Eight household skills") && text.contains("tea making"));
    let request = "Can you help me put the little table together?";
    // The fused default: WordNet knows none of the parts (blue_leg, ...), so the new skill's
    // seed term counts as average instead of as unrelated.
    let o = teamtree(&["ask", request, "--skills", &path("skills.yaml"), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = json(&o);
    assert_eq!(v["chosen"]["skill"], "tabletop assembly", "{v}");
    // The tabletop scenario with the request in place of its tree.
    let scenario =
        std::fs::read_to_string("examples/tabletop_demo.scenario.yaml").expect("scenario");
    let tree_line = scenario
        .lines()
        .find(|l| l.starts_with("tree:"))
        .expect("a tree line");
    let with_request = scenario.replace(
        tree_line,
        &format!(
            "request: {{ by: human1, utterance: \"{request}\", skills: skills.yaml, method: fused, answers: [\"yes\"] }}"
        ),
    );
    std::fs::write(dir.join("scenario.yaml"), with_request).expect("write scenario");
    let o = teamtree(&["run", &path("scenario.yaml"), "--json"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        stdout(&o),
        String::from_utf8_lossy(&o.stderr)
    );
    let v = json(&o);
    assert_eq!(v["completed"], true, "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}
