//! Perception on synthetic frames drawn with OpenCV, with known answers.

use std::f64::consts::PI;

use teamtree_hal::{ColorEncoding, HalError};
use teamtree_kinematics::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use teamtree_perception::synth::{
    blank_frame, draw_disk, draw_marker, draw_rect, GLARE_BGR, SKIN_BGR,
};
use teamtree_perception::{
    BlobSpec, ColorBlobTracker, HandConfig, HandDetector, MarkerDetector, MarkerDictionary,
    PerceptionError,
};

const TABLE: [u8; 3] = [90, 95, 100];

fn detector() -> HandDetector {
    HandDetector::new(HandConfig::default()).expect("default config is valid")
}

#[test]
fn skin_blob_gives_centroid_area_and_3d_position() {
    let mut f = blank_frame(640, 480, TABLE, Some(1500));
    draw_disk(&mut f, (200, 150), 40, SKIN_BGR, Some(900)).expect("draw");
    let h = detector().detect(&f).expect("ok").expect("a hand");
    assert!((h.pixel.0 - 200.0).abs() < 0.5, "{:?}", h.pixel);
    assert!((h.pixel.1 - 150.0).abs() < 0.5, "{:?}", h.pixel);
    let disk = PI * 40.0 * 40.0;
    assert!((h.area_px - disk).abs() / disk < 0.03, "{}", h.area_px);
    assert_eq!(h.candidates, 1);
    let p = h.camera_point.expect("depth under the hand");
    let want = f.intrinsics.deproject(h.pixel.0, h.pixel.1, 0.9);
    for i in 0..3 {
        assert!((p[i] - want[i]).abs() < 1e-9, "{p:?} vs {want:?}");
    }
    // The depth is taken from the hand's own pixels (0.9 m), not the table behind (1.5 m).
    assert!((p[2] - 0.9).abs() < 1e-9);
    // Camera 1.2 m above the table origin, looking straight down (optical z = table -z,
    // optical x = table x, optical y = table -y).
    let table_from_camera = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 1.2),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    );
    let t = h.point_in(&table_from_camera).expect("has 3D");
    assert!((t[0] - p[0]).abs() < 1e-9);
    assert!((t[1] + p[1]).abs() < 1e-9);
    assert!((t[2] - 0.3).abs() < 1e-9, "{t:?}");
}

#[test]
fn no_hand_when_only_table_objects_and_glare() {
    let mut f = blank_frame(640, 480, TABLE, None);
    draw_rect(&mut f, (50, 300, 120, 80), [200, 60, 30]).expect("draw");
    draw_disk(&mut f, (500, 100), 45, [30, 30, 200], None).expect("draw");
    draw_disk(&mut f, (320, 240), 60, GLARE_BGR, None).expect("draw");
    assert_eq!(detector().detect(&f).expect("ok"), None);
}

#[test]
fn the_largest_of_two_skin_regions_wins() {
    let mut f = blank_frame(640, 480, TABLE, None);
    draw_disk(&mut f, (100, 100), 25, SKIN_BGR, None).expect("draw");
    draw_disk(&mut f, (450, 320), 55, SKIN_BGR, None).expect("draw");
    let h = detector().detect(&f).expect("ok").expect("a hand");
    assert_eq!(h.candidates, 2);
    assert!((h.pixel.0 - 450.0).abs() < 0.5 && (h.pixel.1 - 320.0).abs() < 0.5);
    assert_eq!(h.camera_point, None, "no depth image");
    let (x, y, w, hh) = h.bbox;
    assert!(
        (394..=396).contains(&x) && (264..=266).contains(&y),
        "{:?}",
        h.bbox
    );
    assert!(
        (110..=112).contains(&w) && (110..=112).contains(&hh),
        "{:?}",
        h.bbox
    );
}

#[test]
fn glare_on_the_hand_does_not_move_it_and_glare_alone_is_no_hand() {
    let mut f = blank_frame(640, 480, TABLE, None);
    draw_disk(&mut f, (300, 200), 50, SKIN_BGR, None).expect("draw");
    // A specular spot inside the hand and a bright reflection elsewhere.
    draw_disk(&mut f, (310, 190), 12, GLARE_BGR, None).expect("draw");
    draw_disk(&mut f, (100, 400), 40, GLARE_BGR, None).expect("draw");
    let h = detector().detect(&f).expect("ok").expect("a hand");
    assert!((h.pixel.0 - 300.0).abs() < 0.5 && (h.pixel.1 - 200.0).abs() < 0.5);
    assert_eq!(h.candidates, 1);
}

#[test]
fn specks_below_the_minimum_area_are_not_a_hand() {
    let mut f = blank_frame(640, 480, TABLE, None);
    // 0.2 % of 640x480 is 614 px; a radius-10 disk is ~314 px.
    draw_disk(&mut f, (300, 200), 10, SKIN_BGR, None).expect("draw");
    assert_eq!(detector().detect(&f).expect("ok"), None);
}

#[test]
fn rgb_frames_and_downscaling_find_the_same_hand() {
    let mut f = blank_frame(640, 480, TABLE, None);
    draw_disk(&mut f, (420, 260), 45, SKIN_BGR, None).expect("draw");
    let bgr = detector().detect(&f).expect("ok").expect("hand");
    let mut rgb = f.clone();
    rgb.color.encoding = ColorEncoding::Rgb8;
    for px in rgb.color.data.chunks_exact_mut(3) {
        px.swap(0, 2);
    }
    let h = detector().detect(&rgb).expect("ok").expect("hand");
    assert_eq!(h.pixel, bgr.pixel);
    let mut half = HandDetector::new(HandConfig {
        downscale: 2,
        ..HandConfig::default()
    })
    .expect("valid");
    let h = half.detect(&f).expect("ok").expect("hand");
    assert!(
        (h.pixel.0 - 420.0).abs() < 1.5 && (h.pixel.1 - 260.0).abs() < 1.5,
        "{h:?}"
    );
}

#[test]
fn bad_frames_and_configs_are_named() {
    let mut f = blank_frame(8, 8, TABLE, None);
    f.frame_id = "kinect1_rgb".into();
    f.color.encoding = ColorEncoding::Mono8;
    f.color.data.truncate(64);
    let e = detector().detect(&f).expect_err("mono has no color");
    assert!(matches!(e, PerceptionError::UnsupportedEncoding { .. }));
    assert!(e.to_string().contains("kinect1_rgb"), "{e}");
    let mut f = blank_frame(8, 8, TABLE, None);
    f.color.data.pop();
    let e = detector().detect(&f).expect_err("short data");
    assert!(
        matches!(e, PerceptionError::BadFrame(HalError::BadFrame { .. })),
        "{e}"
    );
    let Err(e) = HandDetector::new(HandConfig {
        open_kernel: 4,
        ..HandConfig::default()
    }) else {
        panic!("an even kernel is invalid")
    };
    assert!(e.to_string().contains("hand.open_kernel"), "{e}");
}

#[test]
fn aruco_marker_pose_is_recovered() {
    let mut f = blank_frame(640, 480, [235, 235, 235], None);
    let truth = Isometry3::from_parts(
        Translation3::new(0.05, -0.03, 0.6),
        // Facing the camera (marker z toward it: pi about x), then tilted.
        UnitQuaternion::from_euler_angles(0.35, -0.25, 0.4)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    );
    draw_marker(&mut f, MarkerDictionary::Dict4x4_50, 7, 0.1, &truth).expect("draw");
    let d = MarkerDetector::new(MarkerDictionary::Dict4x4_50, 0.1).expect("valid");
    let found = d.detect(&f).expect("ok");
    assert_eq!(found.len(), 1, "{found:?}");
    let m = &found[0];
    assert_eq!(m.id, 7);
    let p = m.position();
    let t = truth.translation.vector;
    let err = ((p[0] - t.x).powi(2) + (p[1] - t.y).powi(2) + (p[2] - t.z).powi(2)).sqrt();
    assert!(err < 0.005, "position off by {err} m: {p:?}");
    let angle = m.camera_from_marker.rotation.angle_to(&truth.rotation);
    assert!(
        angle < 2f64.to_radians(),
        "rotation off by {} deg",
        angle.to_degrees()
    );
    assert!(m.reprojection_px < 1.0, "{}", m.reprojection_px);
    // The same marker in a 5x5 dictionary is not found.
    let other = MarkerDetector::new(MarkerDictionary::Dict5x5_100, 0.1).expect("valid");
    assert!(other.detect(&f).expect("ok").is_empty());
    assert!(MarkerDetector::new(MarkerDictionary::Dict4x4_50, 0.0).is_err());
}

fn red_cup() -> BlobSpec {
    BlobSpec {
        object: "red_cup".into(),
        hsv_low: [170, 120, 70],
        hsv_high: [10, 255, 255],
        min_area_px: 100.0,
    }
}

#[test]
fn blob_tracker_notices_a_moved_object_and_settles() {
    let mut tracker = ColorBlobTracker::new(vec![
        red_cup(),
        BlobSpec {
            object: "blue_box".into(),
            hsv_low: [100, 120, 70],
            hsv_high: [130, 255, 255],
            min_area_px: 100.0,
        },
    ])
    .expect("valid");
    let scene = |cup: (i32, i32)| {
        let mut f = blank_frame(640, 480, TABLE, None);
        draw_disk(&mut f, cup, 30, [30, 30, 200], None).expect("draw");
        draw_rect(&mut f, (400, 300, 60, 40), [200, 60, 30]).expect("draw");
        f
    };
    let o = tracker.observe(&scene((100, 100))).expect("ok");
    assert_eq!(o[0].object, "red_cup");
    let p = o[0].pixel.expect("cup seen");
    assert!((p.0 - 100.0).abs() < 0.5 && (p.1 - 100.0).abs() < 0.5);
    assert!(!o[0].moved && !o[1].moved);
    let o = tracker.observe(&scene((105, 100))).expect("ok");
    assert!(!o[0].moved, "5 px is within the 15 px threshold");
    let o = tracker.observe(&scene((200, 100))).expect("ok");
    assert!(o[0].moved && !o[0].metric);
    assert!(
        (o[0].displacement - 100.0).abs() < 0.5,
        "{}",
        o[0].displacement
    );
    assert!(!o[1].moved);
    tracker.settle("red_cup").expect("known");
    let o = tracker.observe(&scene((200, 100))).expect("ok");
    assert!(!o[0].moved);
    assert!(tracker.settle("mug").is_err());
    // Gone from view: not seen, not "moved".
    let o = tracker
        .observe(&blank_frame(640, 480, TABLE, None))
        .expect("ok");
    assert_eq!(o[0].pixel, None);
}

#[test]
fn blob_tracker_uses_metres_with_depth() {
    let mut tracker = ColorBlobTracker::new(vec![red_cup()]).expect("valid");
    let mut f = blank_frame(640, 480, TABLE, Some(1000));
    draw_disk(&mut f, (320, 240), 30, [30, 30, 200], Some(1000)).expect("draw");
    let o = tracker.observe(&f).expect("ok");
    assert!(o[0].metric && !o[0].moved);
    // The cup lifted 10 cm toward the camera (as if carried): same pixel, 0.1 m closer.
    let mut g = blank_frame(640, 480, TABLE, Some(1000));
    draw_disk(&mut g, (320, 240), 30, [30, 30, 200], Some(900)).expect("draw");
    let o = tracker.observe(&g).expect("ok");
    assert!(o[0].moved, "{:?}", o[0]);
    assert!(
        (o[0].displacement - 0.1).abs() < 1e-3,
        "{}",
        o[0].displacement
    );
    let dup = ColorBlobTracker::new(vec![red_cup(), red_cup()]);
    assert!(matches!(dup, Err(PerceptionError::BadConfig { .. })));
}

#[test]
fn aruco_at_1080p_searched_shrunk_keeps_full_size_accuracy() {
    let truth = Isometry3::from_parts(
        // The pose of aruco_marker_pose_is_recovered, seen at 1080p (3x the pixels per metre).
        Translation3::new(0.05, -0.03, 0.6),
        UnitQuaternion::from_euler_angles(0.35, -0.25, 0.4)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    );
    let mut f = blank_frame(1920, 1080, [235, 235, 235], None);
    draw_marker(&mut f, MarkerDictionary::Dict4x4_50, 3, 0.1, &truth).expect("draw");
    let mut d = MarkerDetector::new(MarkerDictionary::Dict4x4_50, 0.1).expect("valid");
    assert_eq!(d.max_work_width, 960, "1080p is searched at half size");
    let shrunk = d.detect(&f).expect("ok");
    d.max_work_width = 0;
    let full = d.detect(&f).expect("ok");
    for found in [&shrunk, &full] {
        assert_eq!(found.iter().map(|m| m.id).collect::<Vec<_>>(), [3]);
        let m = &found[0];
        let p = m.position();
        let t = truth.translation.vector;
        let err = ((p[0] - t.x).powi(2) + (p[1] - t.y).powi(2) + (p[2] - t.z).powi(2)).sqrt();
        assert!(err < 0.005, "position off by {err} m: {p:?}");
        let angle = m.camera_from_marker.rotation.angle_to(&truth.rotation);
        assert!(angle < 2f64.to_radians(), "{} deg", angle.to_degrees());
        assert!(m.reprojection_px < 1.0, "{}", m.reprojection_px);
    }
    let (a, b) = (shrunk[0].position(), full[0].position());
    let gap = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    assert!(gap < 0.001, "shrunk search moved the pose by {gap} m");
    // The refined corners agree with the full-size detector's to a fraction of a pixel.
    for (a, b) in shrunk[0].corners.iter().zip(full[0].corners.iter()) {
        let e = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
        assert!(e < 0.5, "corner {a:?} vs {b:?}");
    }
}

#[test]
fn blobs_at_1080p_are_measured_at_full_size() {
    let scene = |cup: (i32, i32)| {
        let mut f = blank_frame(1920, 1080, TABLE, None);
        draw_disk(&mut f, cup, 60, [30, 30, 200], None).expect("draw");
        draw_rect(&mut f, (1200, 700, 150, 100), [200, 60, 30]).expect("draw");
        // A thin red line (2 px) too small to be the cup.
        draw_rect(&mut f, (100, 1000, 400, 2), [30, 30, 200]).expect("draw");
        f
    };
    let specs = || {
        vec![
            BlobSpec {
                min_area_px: 400.0,
                ..red_cup()
            },
            BlobSpec {
                object: "blue_box".into(),
                hsv_low: [100, 120, 70],
                hsv_high: [130, 255, 255],
                min_area_px: 400.0,
            },
        ]
    };
    let mut shrunk = ColorBlobTracker::new(specs()).expect("valid");
    assert_eq!(shrunk.max_work_width, 640);
    let mut full = ColorBlobTracker::new(specs()).expect("valid");
    full.max_work_width = 0;
    let f = scene((301, 250));
    let a = shrunk.observe(&f).expect("ok");
    let b = full.observe(&f).expect("ok");
    for (x, y) in a.iter().zip(b.iter()) {
        assert_eq!(x.pixel, y.pixel, "{} centroid", x.object);
        assert_eq!(x.area_px, y.area_px, "{} area", x.object);
    }
    let p = a[0].pixel.expect("cup");
    assert!(
        (p.0 - 301.0).abs() < 0.5 && (p.1 - 250.0).abs() < 0.5,
        "{p:?}"
    );
    let disk = PI * 60.0 * 60.0;
    assert!(
        (a[0].area_px - disk).abs() / disk < 0.03,
        "{}",
        a[0].area_px
    );
    let q = a[1].pixel.expect("box");
    assert!(
        (q.0 - 1274.5).abs() < 0.5 && (q.1 - 749.5).abs() < 0.5,
        "{q:?}"
    );
    // Moving the cup 40 px is noticed; the box stays put.
    let o = shrunk.observe(&scene((341, 250))).expect("ok");
    assert!(o[0].moved && !o[1].moved, "{o:?}");
    assert!(
        (o[0].displacement - 40.0).abs() < 0.5,
        "{}",
        o[0].displacement
    );
}

#[test]
fn a_skin_toned_table_is_background_once_its_depth_is_known() {
    // A wooden table fills the view (skin-toned in YCrCb); the hand is 0.3 m in front of it.
    let wood = [40, 90, 150];
    let empty = blank_frame(640, 480, wood, Some(1200));
    let mut f = empty.clone();
    draw_disk(&mut f, (420, 200), 40, SKIN_BGR, Some(900)).expect("draw");
    let mut d = detector();
    let h = d.detect(&f).expect("ok").expect("skin");
    assert!(h.area_px > 0.9 * 640.0 * 480.0, "the table is skin: {h:?}");
    d.set_background(empty.depth.as_ref().expect("depth"))
        .expect("same size");
    assert!(d.has_background());
    let h = d.detect(&f).expect("ok").expect("the hand");
    assert!(
        (h.pixel.0 - 420.0).abs() < 0.5 && (h.pixel.1 - 200.0).abs() < 0.5,
        "{h:?}"
    );
    let disk = PI * 40.0 * 40.0;
    assert!((h.area_px - disk).abs() / disk < 0.03, "{}", h.area_px);
    let p = h.camera_point.expect("depth");
    assert!((p[2] - 0.9).abs() < 1e-9);
    // The empty table alone: no hand. A hand resting 1 cm above the table is below the 2 cm
    // margin and does not count either.
    assert_eq!(d.detect(&empty).expect("ok"), None);
    let mut flat = empty.clone();
    draw_disk(&mut flat, (420, 200), 40, SKIN_BGR, Some(1190)).expect("draw");
    assert_eq!(d.detect(&flat).expect("ok"), None);
    // Downscaled work finds the same hand.
    let mut half = HandDetector::new(HandConfig {
        downscale: 2,
        ..HandConfig::default()
    })
    .expect("valid");
    half.set_background(empty.depth.as_ref().expect("depth"))
        .expect("same size");
    let h = half.detect(&f).expect("ok").expect("hand");
    assert!(
        (h.pixel.0 - 420.0).abs() < 1.5 && (h.pixel.1 - 200.0).abs() < 1.5,
        "{h:?}"
    );
    // A frame without depth, or of another size, is refused and named.
    let mut no_depth = f.clone();
    no_depth.depth = None;
    no_depth.frame_id = "kinect2_rgb".into();
    let e = d.detect(&no_depth).expect_err("needs depth");
    assert!(matches!(e, PerceptionError::DepthMismatch { .. }), "{e}");
    assert!(e.to_string().contains("kinect2_rgb"), "{e}");
    let e = d
        .detect(&blank_frame(320, 240, wood, Some(1200)))
        .expect_err("size");
    assert!(e.to_string().contains("320x240"), "{e}");
    d.clear_background();
    assert!(d.detect(&f).expect("ok").expect("skin").area_px > 0.9 * 640.0 * 480.0);
    assert!(HandDetector::new(HandConfig {
        min_foreground_m: 0.0,
        ..HandConfig::default()
    })
    .is_err());
}
