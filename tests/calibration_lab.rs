//! `teamtree calibrate` on the lab path: `teamtree twin serve --calibration-board` is the robot
//! on ROS 2 (loopback only; the test re-runs itself in a loopback-only network namespace), and
//! the same commands as on the in-process twin calibrate the table by touching it through the
//! Baxter driver, the Kinect and the left hand camera from their image topics, and check the
//! result on a live frame. The results are compared with the twin's true frames.

mod agents;

use std::path::Path;
use std::process::Command;

use agents::{serve_twin, stop_twin};
use teamtree_drivers::netns::isolate;
use teamtree_kinematics::nalgebra::Isometry3;
use teamtree_kinematics::{ArmKinematics, FrameTree};

fn teamtree(args: &[&str], dir: &Path) -> String {
    let t0 = std::time::Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("teamtree runs");
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    eprintln!(
        "$ teamtree {} ({:.1} s)\n{out}{}",
        args.join(" "),
        t0.elapsed().as_secs_f64(),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "teamtree {} failed", args.join(" "));
    out
}

fn error(got: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
    (
        (got.translation.vector - truth.translation.vector).norm() * 1e3,
        got.rotation.angle_to(&truth.rotation).to_degrees(),
    )
}

#[test]
fn calibrate_against_twin_serve_over_ros2() {
    if !isolate("calibrate_against_twin_serve_over_ros2") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("teamtree-calibrate-lab-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/tea_table.scenario.yaml"
    );
    let lab = dir.join("lab.yaml");
    let (twin, _) = serve_twin(
        scenario,
        &[
            "--domain",
            "71",
            "--only-network",
            "127.0.0.1",
            "--duration",
            "240",
            // Light camera load: on two cores the twin's joint states must still come within
            // the driver's 100 ms watchdog while it renders (anti-aliased) for the calibration.
            "--camera-rate",
            "5",
            "--baxter-camera-rate",
            "2",
            "--calibration-board",
            "--lab-out",
            &lab.to_string_lossy(),
        ]
        .map(String::from),
    );
    // The twin's own calibration, before the tools overwrite it.
    let frames = dir.join("lab.frames.yaml");
    let truth = FrameTree::load(&frames).expect("twin serve wrote its frames");
    std::fs::remove_file(&frames).expect("start from no calibration");
    let lab_s = lab.to_string_lossy().into_owned();

    // The table, guessed 3 cm high; the result as JSON.
    let touched: serde_json::Value = serde_json::from_str(&teamtree(
        &[
            "calibrate",
            "table",
            "--touch",
            "--lab",
            &lab_s,
            "--table-guess",
            "0.65,0,-0.17",
            "--json",
        ],
        &dir,
    ))
    .expect("one JSON document");
    assert_eq!(touched["frame"], "table", "{touched}");
    assert_eq!(touched["parent"], "base", "{touched}");
    assert!(
        touched["views"].as_u64().is_some_and(|v| v >= 3),
        "{touched}"
    );
    assert_eq!(
        touched["error_mm"],
        serde_json::Value::Null,
        "a robot has no truth"
    );
    assert!(touched["translation_m"]
        .as_array()
        .is_some_and(|t| t.len() == 3));
    teamtree(
        &["calibrate", "camera", "--camera", "kinect", "--lab", &lab_s],
        &dir,
    );
    teamtree(
        &[
            "calibrate",
            "camera",
            "--camera",
            "left_hand_camera",
            "--arm",
            "left",
            "--lab",
            &lab_s,
        ],
        &dir,
    );
    let check = teamtree(
        &["calibrate", "check", &lab_s, "--camera", "kinect", "--json"],
        &dir,
    );
    let report = stop_twin(twin);

    let got = FrameTree::load(&frames).expect("the calibration was written");
    let table = error(
        &got.transform("table", "base").expect("table"),
        &truth.transform("table", "base").expect("table"),
    );
    let kinect = error(
        &got.transform("kinect_rgb_optical_frame", "table")
            .expect("kinect"),
        &truth
            .transform("kinect_rgb_optical_frame", "table")
            .expect("kinect"),
    );
    // The twin mounts its hand camera exactly where the URDF says.
    let hand = FrameTree::load(&dir.join("lab.frames.left_gripper.yaml")).expect("hand camera");
    let model = teamtree_urdf::baxter();
    let tip = ArmKinematics::from_model(&model, "left_gripper").expect("arm");
    let cam = ArmKinematics::from_model(&model, "left_hand_camera").expect("camera chain");
    let q = tip.mid_limits();
    let urdf = tip.fk(&q).expect("fk").inverse() * cam.fk(&q[..cam.dof()]).expect("fk");
    let hand = error(
        &hand
            .transform("left_hand_camera_rgb_optical_frame", "left_gripper")
            .expect("hand camera frame"),
        &urdf,
    );
    println!(
        "FIGURES over ROS 2: table {:.2} mm {:.3} deg; kinect {:.2} mm {:.3} deg; left hand camera {:.2} mm {:.3} deg",
        table.0, table.1, kinect.0, kinect.1, hand.0, hand.1
    );
    assert!(table.0 < 3.0 && table.1 < 0.3, "table {table:?}");
    assert!(kinect.0 < 5.0 && kinect.1 < 0.5, "kinect {kinect:?}");
    assert!(hand.0 < 5.0 && hand.1 < 0.5, "hand camera {hand:?}");
    let v: serde_json::Value = serde_json::from_str(check.trim()).expect("check JSON");
    assert_eq!(v["stale"], false, "{v}");
    assert!(
        report["out_of_limits"] == serde_json::json!([0, 0]),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
