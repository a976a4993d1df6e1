//! Perception on frames the MuJoCo twin renders (Mesa EGL offscreen, no GPU needed): the hand
//! detector finds the simulated person's hand at its true table-frame position, reports no
//! hand when it is out of view, and the color-blob tracker notices the one object that was
//! moved and no other.

use std::time::Duration;

use teamtree_hal::{Camera, Frame};
use teamtree_mujoco::{CameraMode, CameraSpec, MjCamera, MujocoTwin, ObjectSpec, SceneSpec, Shape};
use teamtree_perception::{BlobSpec, ColorBlobTracker, HandConfig, HandDetector};

const W: u32 = 320;
const H: u32 = 240;

fn scene() -> SceneSpec {
    let mut s = SceneSpec {
        cameras: vec![CameraSpec {
            width: W,
            height: H,
            ..CameraSpec::default()
        }],
        ..SceneSpec::default()
    };
    let cube = Shape::Box {
        size: [0.06, 0.06, 0.06],
    };
    s.objects = vec![
        // Yellow, not red: a red object would be tracked against the reds of the scene.
        ObjectSpec::new(
            "yellow_cup",
            Shape::Cylinder {
                radius: 0.035,
                height: 0.09,
            },
            [0.9, 0.8, 0.05, 1.0],
            [0.05, -0.25, 0.0],
        ),
        ObjectSpec::new("blue_box", cube, [0.05, 0.1, 0.85, 1.0], [-0.05, 0.0, 0.0]),
        ObjectSpec::new("green_box", cube, [0.05, 0.7, 0.1, 1.0], [0.1, 0.25, 0.0]),
    ];
    s
}

fn twin() -> MujocoTwin {
    MujocoTwin::new(
        scene(),
        &teamtree_urdf::baxter(),
        &teamtree_urdf::BAXTER_ARMS,
        CameraMode::Rendered,
    )
    .expect("the scene loads")
}

fn frame(twin: &MujocoTwin, cam: &MjCamera) -> Frame {
    twin.advance(Duration::from_millis(40));
    cam.next_frame(Duration::from_secs(1))
        .expect("the twin renders offscreen (Mesa EGL)")
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn the_rendered_hand_is_found_at_its_true_table_position_and_not_when_away() {
    let twin = twin();
    let cam = twin.camera("kinect").expect("camera");
    let empty = frame(&twin, &cam);
    let mut detector = HandDetector::new(HandConfig::default()).expect("valid");
    detector
        .set_background(empty.depth.as_ref().expect("rendered depth"))
        .expect("same size");
    assert_eq!(detector.detect(&empty).expect("ok"), None, "no hand yet");
    // (Without the background the tan table passes as skin in YCrCb:
    // the "hand" would be most of the image.)
    let table_cam = cam.table_from_camera(&twin.scene().table);
    let scene = twin.scene().clone();
    // The palm (a 9 x 8 x 2.4 cm box, fingers toward +x) at several places above the table.
    let places = [
        [0.0, 0.0, 0.10],
        [0.15, -0.2, 0.06],
        [-0.1, 0.3, 0.15],
        [0.25, 0.15, 0.08],
    ];
    twin.add_hand("alice", scene.table_to_world(places[0]))
        .expect("a hand slot");
    for p in places {
        twin.set_hand_target("alice", scene.table_to_world(p), 20.0)
            .expect("target");
        let f = frame(&twin, &cam);
        let truth = scene.world_to_table(twin.hand_position("alice").expect("hand"));
        assert!(dist(truth, p) < 1e-6, "the hand arrived: {truth:?}");
        let h = detector
            .detect(&f)
            .expect("ok")
            .unwrap_or_else(|| panic!("no hand found at {p:?}"));
        // The pixel is the true centre's projection, give or take the fingers' share of the
        // skin region (they extend the palm by 4.5 cm on one side).
        let (u, v) = cam.see(scene.table_to_world(p)).pixel.expect("in view");
        let px = ((h.pixel.0 - u).powi(2) + (h.pixel.1 - v).powi(2)).sqrt();
        assert!(px < 8.0, "pixel {:?} vs truth ({u:.1}, {v:.1})", h.pixel);
        let seen = h.point_in(&table_cam).expect("depth under the hand");
        // The camera sees the palm's upper surface (1.2 cm above its centre) and the fingers
        // (4.5 cm beyond a 9 cm palm) pull the centroid toward +x by up to 2.25 cm. Measured
        // at these four places: 25-29 mm with MuJoCo's shadows and 4x multisampling, 24-31 mm
        // with the twin's fast rendering (no shadows, no multisampling, the default since
        // `teamtree bench render`): the skin region differs by a few mm between the two.
        // 3.5 cm covers both.
        let e = dist(seen, truth);
        println!("hand at {p:?}: seen {:.1} mm off", e * 1e3);
        assert!(
            e < 0.035,
            "hand at {truth:?}, seen at {seen:?}: {e:.3} m off"
        );
        assert_eq!(
            h.candidates, 1,
            "only the hand is skin in front of the table"
        );
    }
    // Away from the table, out of the camera's view: no hand.
    twin.set_hand_target("alice", [0.65, 2.5, 0.3], 50.0)
        .expect("target");
    twin.advance(Duration::from_millis(200));
    let away = twin.hand_position("alice").expect("hand");
    assert_eq!(cam.see(away).pixel, None, "the hand left the view");
    assert_eq!(detector.detect(&frame(&twin, &cam)).expect("ok"), None);
}

fn blob_specs() -> Vec<BlobSpec> {
    let spec = |object: &str, lo: [u8; 3], hi: [u8; 3]| BlobSpec {
        object: object.into(),
        hsv_low: lo,
        hsv_high: hi,
        min_area_px: 30.0,
    };
    vec![
        // Saturation above the tan table's (~0.5).
        spec("yellow_cup", [20, 170, 60], [35, 255, 255]),
        spec("blue_box", [105, 120, 40], [130, 255, 255]),
        spec("green_box", [45, 120, 40], [80, 255, 255]),
    ]
}

#[test]
fn the_blob_tracker_notices_the_moved_object_and_nothing_else() {
    let twin = twin();
    let cam = twin.camera("kinect").expect("camera");
    let mut tracker = ColorBlobTracker::new(blob_specs()).expect("valid");
    let first = tracker.observe(&frame(&twin, &cam)).expect("ok");
    for o in &first {
        let truth = twin.object_pose(&o.object).expect("object").position;
        let (u, v) = cam.see(truth).pixel.expect("in view");
        let p = o.pixel.unwrap_or_else(|| panic!("{} not seen", o.object));
        let px = ((p.0 - u).powi(2) + (p.1 - v).powi(2)).sqrt();
        assert!(
            px < 6.0,
            "{}: blob at {p:?}, centre projects to ({u:.1}, {v:.1})",
            o.object
        );
        assert!(o.metric && !o.moved, "{o:?}");
    }
    // Time passes, nothing moves.
    twin.advance(Duration::from_millis(500));
    let still = tracker.observe(&frame(&twin, &cam)).expect("ok");
    for o in &still {
        assert!(o.metric && !o.moved, "{o:?}");
        assert!(o.displacement < 0.01, "{}: {} m", o.object, o.displacement);
    }
    // The person slides the blue box 15 cm along the table and takes the hand away.
    let scene = twin.scene().clone();
    let start = twin.object_pose("blue_box").expect("box").position;
    let above = |p: [f64; 3]| [p[0], p[1], p[2] + 0.045];
    twin.add_hand("alice", above(start)).expect("hand");
    twin.advance(Duration::from_millis(20));
    twin.hand_grab("alice", "blue_box", 0.08)
        .expect("within reach");
    let to = [start[0], start[1] - 0.15, start[2]];
    twin.set_hand_target("alice", above(to), 0.5)
        .expect("target");
    twin.advance(Duration::from_millis(600));
    assert_eq!(
        twin.hand_release("alice").expect("hand").as_deref(),
        Some("blue_box")
    );
    twin.set_hand_target("alice", [0.65, 2.5, 0.3], 50.0)
        .expect("target");
    twin.advance(Duration::from_millis(300));
    let end = twin.object_pose("blue_box").expect("box").position;
    let moved_by = dist(scene.world_to_table(start), scene.world_to_table(end));
    assert!(
        (moved_by - 0.15).abs() < 0.02,
        "the twin moved it {moved_by} m"
    );
    let after = tracker.observe(&frame(&twin, &cam)).expect("ok");
    let by_name = |n: &str| after.iter().find(|o| o.object == n).expect("tracked");
    let blue = by_name("blue_box");
    assert!(blue.moved && blue.metric, "{blue:?}");
    assert!(
        (blue.displacement - moved_by).abs() < 0.03,
        "seen moved {} m, truly {moved_by} m",
        blue.displacement
    );
    for n in ["yellow_cup", "green_box"] {
        let o = by_name(n);
        assert!(!o.moved && o.displacement < 0.01, "{o:?}");
    }
    // Once settled, the new place is the reference.
    tracker.settle("blue_box").expect("known");
    let settled = tracker.observe(&frame(&twin, &cam)).expect("ok");
    assert!(settled.iter().all(|o| !o.moved), "{settled:?}");
}
