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

/// The camera world (`CameraWorld`, what a robot or the person watcher reads) on the MuJoCo
/// twin's rendered Kinect view of the tea table: each coloured object where it truly stands,
/// within the grasp's tolerance; the untracked (white) cup where it was given.
#[test]
fn the_camera_world_puts_each_coloured_object_at_its_true_place() {
    use teamtree_hal::World;
    use teamtree_perception::CameraWorld;
    use teamtree_sim::Twin;

    let s = teamtree::run::Scenario::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/tea_table.scenario.yaml"
    )))
    .expect("scenario");
    let twin = teamtree::run::mujoco_twin_with(&s, CameraMode::Rendered, &[]).expect("twin");
    let cam = twin.camera("kinect").expect("camera");
    let table_from_camera = cam.table_from_camera(&twin.scene().table);
    let truth = Twin::objects(&twin);
    let objects: Vec<_> = s
        .file
        .objects
        .iter()
        .map(|o| {
            let rgba = teamtree::run::parse_color(&o.color).expect("colour");
            let spec = BlobSpec::for_color(&o.name, [rgba[0], rgba[1], rgba[2]], 40.0);
            (o.name.clone(), o.pose, spec)
        })
        .collect();
    let world = CameraWorld::new(
        cam.clone(),
        "table",
        teamtree_hal::Pose::translation(Twin::table_origin(&twin)),
        table_from_camera,
        &objects,
        "human1",
    )
    .expect("camera world");
    let mut seen = Vec::new();
    for _ in 0..10 {
        twin.advance(Duration::from_millis(100));
        seen = world.objects().expect("objects");
    }
    let mut report = Vec::new();
    for o in &seen {
        let t = truth[&o.name];
        let e = ((o.position[0] - t[0]).powi(2) + (o.position[1] - t[1]).powi(2)).sqrt();
        report.push(format!(
            "{} {:.1} mm ({:+.1}, {:+.1})",
            o.name,
            e * 1e3,
            (o.position[0] - t[0]) * 1e3,
            (o.position[1] - t[1]) * 1e3
        ));
        let tracked = objects
            .iter()
            .any(|(n, _, spec)| *n == o.name && spec.is_some());
        assert!(
            !tracked || o.stamp > teamtree_hal::Time::ZERO,
            "{} never seen",
            o.name
        );
    }
    println!(
        "FIGURES: camera world on the Kinect view, x-y error: {}",
        report.join(", ")
    );
    for o in &seen {
        let t = truth[&o.name];
        let e = ((o.position[0] - t[0]).powi(2) + (o.position[1] - t[1]).powi(2)).sqrt();
        assert!(
            e < 0.01,
            "{} seen {:.1} mm from where it stands: {report:?}",
            o.name,
            e * 1e3
        );
    }
}

/// An object that carries an ArUco marker on its top (a coaster: a printed 8 cm marker lying on
/// the table) is where the camera world sees the marker's centre, whatever its given position.
#[test]
fn the_camera_world_finds_an_object_by_its_marker() {
    use teamtree_hal::World;
    use teamtree_mujoco::SheetSpec;
    use teamtree_perception::{BoardSpec, CameraWorld, MarkerDetector, MarkerDictionary};
    use teamtree_sim::Twin;

    let marker = BoardSpec {
        dictionary: MarkerDictionary::Dict4x4_50,
        markers: [1, 1],
        marker_length: 0.08,
        separation: 0.01,
        first_id: 7,
    };
    let (width, height, gray) = marker.image(2000.0).expect("marker image");
    let at = [0.05, -0.12];
    let scene = SceneSpec {
        cameras: vec![CameraSpec {
            width: 640,
            height: 480,
            ..CameraSpec::default()
        }],
        sheets: vec![SheetSpec {
            name: "coaster".into(),
            position: [at[0], at[1], 0.0],
            yaw: 0.3,
            size: marker.size(),
            width,
            height,
            gray,
        }],
        ..SceneSpec::default()
    };
    let twin = MujocoTwin::new(
        scene,
        &teamtree_urdf::baxter(),
        &teamtree_urdf::BAXTER_ARMS,
        CameraMode::Rendered,
    )
    .expect("the scene loads");
    let cam = twin.camera("kinect").expect("camera");
    let table_from_camera = cam.table_from_camera(&twin.scene().table);
    // Given 5 cm off: the camera corrects it.
    let given = [at[0] + 0.05, at[1], 0.0];
    let world = CameraWorld::new(
        cam.clone(),
        "table",
        teamtree_hal::Pose::translation(Twin::table_origin(&twin)),
        table_from_camera,
        &[("coaster".to_string(), given, None)],
        "human1",
    )
    .expect("camera world")
    .with_markers(
        MarkerDetector::new(MarkerDictionary::Dict4x4_50, 0.08).expect("detector"),
        &[("coaster".to_string(), 7)],
    )
    .expect("markers");
    let mut seen = Vec::new();
    for _ in 0..5 {
        twin.advance(Duration::from_millis(100));
        seen = world.objects().expect("objects");
    }
    let coaster = seen.iter().find(|o| o.name == "coaster").expect("coaster");
    let e = ((coaster.position[0] - at[0]).powi(2) + (coaster.position[1] - at[1]).powi(2)).sqrt();
    println!(
        "FIGURES: camera world, ArUco object 8 cm on the 640x480 Kinect view: {:.1} mm from its true place",
        e * 1e3
    );
    assert!(
        coaster.stamp > teamtree_hal::Time::ZERO,
        "the marker was never seen"
    );
    assert!(e < 0.005, "seen at {:?}, truly at {at:?}", coaster.position);
    // A marker id in use twice is refused by name.
    let again = CameraWorld::new(
        cam.clone(),
        "table",
        teamtree_hal::Pose::translation(Twin::table_origin(&twin)),
        table_from_camera,
        &[
            ("coaster".to_string(), given, None),
            ("tray".to_string(), given, None),
        ],
        "human1",
    )
    .expect("camera world")
    .with_markers(
        MarkerDetector::new(MarkerDictionary::Dict4x4_50, 0.08).expect("detector"),
        &[("coaster".to_string(), 7), ("tray".to_string(), 7)],
    );
    let e = again.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("markers.tray") && e.contains("marker 7"), "{e}");
}
