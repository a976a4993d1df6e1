//! Live calibration on the in-process MuJoCo twin, where the true frames are known: the arm
//! touches the table in physics; the Kinect-like camera and the left hand camera see the board
//! of ArUco markers lying on the table in frames the twin renders (found by OpenCV); the check
//! reprojects the result on a live frame and calls a moved camera stale.

use std::path::PathBuf;

use teamtree::calibrate::live::{self, IntrinsicsSource};
use teamtree::calibrate::{check, Rig};
use teamtree_hal::Side;
use teamtree_kinematics::nalgebra::{Isometry3, Translation3};

fn scenario() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/tea_table.scenario.yaml")
}

/// One twin at a time: each renders and simulates on every core.
static ONE_TWIN: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_twin() -> std::sync::MutexGuard<'static, ()> {
    ONE_TWIN.lock().unwrap_or_else(|p| p.into_inner())
}

/// `name` in a folder of this test's own.
fn tmp(test: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "teamtree_calibration_twin_{}_{test}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).expect("temp dir");
    d.join(name)
}

fn within(what: &str, r: &live::LiveResult, mm: f64, deg: f64) {
    let (m, d) = r.error.expect("the twin knows the truth");
    println!(
        "FIGURES {what}: {:.2} mm, {:.3} deg from the truth; {} views; {:.1} s wall; {}",
        m * 1e3,
        d,
        r.calibration.views,
        r.wall_s,
        r.calibration.residual
    );
    assert!(
        m * 1e3 < mm && d < deg,
        "{what}: {:.2} mm {d:.3} deg",
        m * 1e3
    );
}

#[test]
fn table_fixed_camera_and_hand_camera_calibrate_on_the_twin_and_a_moved_camera_is_stale() {
    let _one = one_twin();
    let frames = tmp("all", "frames.yaml");
    let _ = std::fs::remove_file(&frames);
    let mut rig = Rig::twin(&scenario(), &frames).expect("the twin with the board");

    // A hand camera cannot be calibrated before the table (the board's place is on it).
    let e = live::hand_camera(
        &rig,
        "left_hand_camera",
        Side::Left,
        IntrinsicsSource::CameraInfo,
    )
    .err()
    .expect("no table yet");
    assert!(
        matches!(e, teamtree::calibrate::CalibrateError::Rig(_)),
        "{e:?}"
    );
    assert!(e.to_string().contains("calibrate the table first"), "{e}");

    // The table, guessed 3 cm too high and 1 degree tilted.
    let truth = rig.truth.clone().expect("truth");
    let table = truth.transform("table", "base").expect("table");
    let guess = Translation3::new(0.0, 0.0, 0.03)
        * table
        * Isometry3::rotation(teamtree_kinematics::nalgebra::Vector3::x() * 1f64.to_radians());
    let t = live::touch(&rig, Side::Left, guess).expect("touches the table");
    within("table (touch, left arm)", &t, 3.0, 0.3);
    live::write(&mut rig, &t.calibration, "the test").expect("written");

    let k = live::fixed_camera(&rig, "kinect", 5, IntrinsicsSource::CameraInfo)
        .expect("the kinect sees the board");
    within("kinect (board PnP, CameraInfo)", &k, 5.0, 0.5);
    let kb = live::fixed_camera(&rig, "kinect", 3, IntrinsicsSource::Board)
        .expect("focal length from the board");
    println!(
        "FIGURES kinect intrinsics from the board: {}",
        kb.lines.join("; ")
    );
    live::write(&mut rig, &k.calibration, "the test").expect("written");

    let h = live::hand_camera(
        &rig,
        "left_hand_camera",
        Side::Left,
        IntrinsicsSource::CameraInfo,
    )
    .expect("hand-eye on the left hand camera");
    within("left hand camera (hand-eye)", &h, 5.0, 0.5);
    println!("FIGURES hand-eye: {}", h.lines.join("; "));
    let hand_file = live::write(&mut rig, &h.calibration, "the test").expect("written");
    assert!(
        hand_file.ends_with("frames.left_gripper.yaml"),
        "{}",
        hand_file.display()
    );
    // The arm is still at its last view: the hand camera checks where it is.
    let hand_check = check::check(&rig, "left_hand_camera", &tmp("all", "hand.png"), None)
        .expect("checks the hand camera");
    println!(
        "FIGURES hand camera check: {} corners, rms {:.2} px",
        hand_check.corners, hand_check.rms_px
    );
    assert!(!hand_check.stale, "{hand_check:?}");
    let written = teamtree_kinematics::FrameTree::load(&frames).expect("reads back");
    let record = written
        .calibration("kinect_rgb_optical_frame")
        .expect("a record");
    assert_eq!(record.method, "PnP");
    assert!(record.date.starts_with("20"), "{}", record.date);

    let png = tmp("all", "check.png");
    let ok = check::check(&rig, "kinect", &png, Some([0.8, 1.2])).expect("checks");
    println!(
        "FIGURES check: {} corners, rms {:.2} px",
        ok.corners, ok.rms_px
    );
    assert!(!ok.stale && ok.rms_px < 1.0, "{ok:?}");
    assert!(std::fs::metadata(&png).expect("png").len() > 1000);
    // The camera "moved" 2 cm since: its frames disagree with the calibration.
    let (parent, pose) = rig.frames.get("kinect_rgb_optical_frame").expect("there");
    let parent = parent.to_string();
    rig.frames
        .set(
            "kinect_rgb_optical_frame",
            &parent,
            Translation3::new(0.02, 0.0, 0.0) * pose,
        )
        .expect("set");
    let moved = check::check(&rig, "kinect", &png, None).expect("checks");
    assert!(moved.stale, "{moved:?}");
    if let Some(d) = frames.parent() {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// The person of the guided calibration: hears the robot's prompts, presses the fingertips onto
/// the next mark (through the arm, as a hand on the cuff would) and says "here".
struct GuidingSpeech {
    prompts: std::sync::Mutex<std::sync::mpsc::Sender<String>>,
    heard: std::sync::Mutex<std::sync::mpsc::Receiver<String>>,
}

impl teamtree_hal::Speech for GuidingSpeech {
    fn say(&self, text: &str) -> Result<(), teamtree_hal::HalError> {
        let _ = self
            .prompts
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .send(text.to_string());
        Ok(())
    }
    fn listen(
        &self,
        timeout: std::time::Duration,
    ) -> Result<Option<teamtree_hal::Utterance>, teamtree_hal::HalError> {
        let rx = self.heard.lock().unwrap_or_else(|p| p.into_inner());
        Ok(rx
            .recv_timeout(timeout)
            .ok()
            .map(|text| teamtree_hal::Utterance {
                stamp: teamtree_hal::Time::ZERO,
                text,
                confidence: 1.0,
            }))
    }
}

#[test]
fn a_person_guides_the_fingertips_to_three_marks_and_says_here() {
    use teamtree_calibration::touch::{lift, press, TouchPlan};
    use teamtree_calibration::ArmMover;

    let _one = one_twin();
    let frames = tmp("guided", "frames.yaml");
    let rig = Rig::twin(&scenario(), &frames).expect("the twin");
    let table = rig
        .truth
        .as_ref()
        .expect("truth")
        .transform("table", "base")
        .expect("table");
    let marks = [[-0.15, 0.05], [0.05, 0.05], [-0.15, 0.3]];
    let (prompt_tx, prompt_rx) = std::sync::mpsc::channel::<String>();
    let (here_tx, here_rx) = std::sync::mpsc::channel::<String>();
    let speech = GuidingSpeech {
        prompts: std::sync::Mutex::new(prompt_tx),
        heard: std::sync::Mutex::new(here_rx),
    };
    let kin =
        teamtree_kinematics::ArmKinematics::from_model(&teamtree_urdf::baxter(), "left_gripper")
            .expect("arm");
    let arm = rig.arm(Side::Left).expect("left");
    let result = std::thread::scope(|s| {
        let (arm_p, kin_p, clock) = (arm.clone(), kin.clone(), rig.clock.clone());
        s.spawn(move || {
            let mover = ArmMover::new(arm_p.as_ref(), &kin_p, clock.as_ref());
            let plan = TouchPlan::around(table, 0.26);
            let mut next = 0;
            for p in prompt_rx {
                if p.starts_with("Guide") {
                    press(&mover, &plan, next, marks[next]).expect("onto the mark");
                    let _ = here_tx.send("okay, here".into());
                } else if p.contains("noted") {
                    lift(&mover, &plan, next, marks[next]).expect("off the mark");
                    next += 1;
                }
            }
        });
        let mover = ArmMover::new(arm.as_ref(), &kin, rig.clock.as_ref());
        let r = teamtree_calibration::guided::guided_table(
            &mover,
            &speech,
            &teamtree_calibration::guided::GuidedPlan::new(3),
            "table",
            "base",
            |_, _| {},
        );
        drop(speech);
        r
    })
    .expect("three points shown");
    let c = teamtree_kinematics::calibrate::calibrate_table(result).expect("fits");
    // The frame's origin is the first mark, its x axis toward the second.
    let want = table * Translation3::new(marks[0][0], marks[0][1], 0.0);
    let dp = (c.pose.translation.vector - want.translation.vector).norm() * 1e3;
    let normal = (c.pose.rotation * teamtree_kinematics::nalgebra::Vector3::z())
        .angle(&(want.rotation * teamtree_kinematics::nalgebra::Vector3::z()))
        .to_degrees();
    let yaw = c.pose.rotation.angle_to(&want.rotation).to_degrees();
    println!(
        "FIGURES guided table (3 points): origin {dp:.2} mm from the first mark, plane tilt {normal:.3} deg, frame {yaw:.3} deg (x from two points 0.2 m apart); {}",
        c.residual
    );
    assert!(dp < 3.0 && normal < 0.3 && yaw < 0.3, "{dp} {normal} {yaw}");
    if let Some(d) = frames.parent() {
        let _ = std::fs::remove_dir_all(d);
    }
}
