//! The twin's Kinect-like camera: rendered frames agree with the geometry and the oracle.

use std::time::Duration;

use teamtree_hal::{Camera, ColorEncoding, HalError};
use teamtree_mujoco::{CameraMode, CameraSpec, MujocoTwin, ObjectSpec, SceneSpec, Shape};

fn scene(width: u32, height: u32) -> SceneSpec {
    let mut s = SceneSpec {
        cameras: vec![CameraSpec {
            width,
            height,
            ..CameraSpec::default()
        }],
        ..SceneSpec::default()
    };
    // A red box off the table centre, so the centre pixel sees the bare table top.
    s.objects.push(ObjectSpec::new(
        "red_box",
        Shape::Box {
            size: [0.08, 0.08, 0.08],
        },
        [1.0, 0.0, 0.0, 1.0],
        [0.0, 0.25, 0.0],
    ));
    s
}

fn twin(width: u32, height: u32, mode: CameraMode) -> MujocoTwin {
    MujocoTwin::new(
        scene(width, height),
        &teamtree_urdf::baxter(),
        &teamtree_urdf::BAXTER_ARMS,
        mode,
    )
    .unwrap()
}

#[test]
fn rendered_frame_matches_intrinsics_geometry_and_oracle() {
    let twin = twin(160, 120, CameraMode::Rendered);
    twin.advance(Duration::from_millis(100));
    let cam = twin.camera("kinect").unwrap();
    let frame = cam.next_frame(Duration::from_secs(1)).unwrap();
    frame.validate("kinect").unwrap();
    assert_eq!((frame.color.width, frame.color.height), (160, 120));
    assert_eq!(frame.color.encoding, ColorEncoding::Rgb8);
    assert_eq!(frame.intrinsics, cam.intrinsics().unwrap());
    assert_eq!(frame.frame_id, "kinect_rgb_optical_frame");
    assert_eq!(frame.stamp, twin.now());
    let k = frame.intrinsics;
    let fy = 60.0 / (43.0f64.to_radians() / 2.0).tan();
    assert!((k.fy - fy).abs() < 1e-9 && (k.cx - 79.5).abs() < 1e-12);

    // Depth where the table centre projects equals its distance along the optical axis.
    let table = twin.scene().table.top_center;
    let seen = cam.see(table);
    let (u, v) = seen.pixel.expect("table centre in view");
    let depth = frame.depth.as_ref().unwrap();
    let d = depth.data[v.round() as usize * 160 + u.round() as usize] as f64 / 1000.0;
    assert!(
        (d - seen.optical[2]).abs() < 0.01,
        "depth {d} m at ({u:.1}, {v:.1}), geometry says {} m",
        seen.optical[2]
    );
    // The sky behind the table is past the far plane: no reading, as on a Kinect.
    assert!(depth.data.iter().all(|&mm| mm == 0 || mm > 300));

    // The oracle's pixel for the red box is red in the rendered image.
    let view = cam.oracle();
    let (name, seen) = &view.objects[0];
    assert_eq!(name, "red_box");
    let (u, v) = seen.pixel.expect("box in view");
    let i = (v.round() as usize * 160 + u.round() as usize) * 3;
    let [r, g, b] = [
        frame.color.data[i],
        frame.color.data[i + 1],
        frame.color.data[i + 2],
    ];
    assert!(
        r > 100 && r as u32 > 2 * g as u32 && r as u32 > 2 * b as u32,
        "rgb {r} {g} {b} at ({u:.0}, {v:.0})"
    );
    // ...and the table pixel is not.
    let (u, v) = cam.see(table).pixel.unwrap();
    let i = (v.round() as usize * 160 + u.round() as usize) * 3;
    assert!(
        frame.color.data[i + 1] > 40,
        "table is brown, not red: {:?}",
        &frame.color.data[i..i + 3]
    );

    // A second frame needs the simulation to move on.
    let e = cam.next_frame(Duration::ZERO).unwrap_err();
    assert!(matches!(e, HalError::Timeout { .. }), "{e}");
    twin.step();
    let f2 = cam.next_frame(Duration::from_secs(1)).unwrap();
    assert!(f2.stamp > frame.stamp);
}

#[test]
fn resolution_is_configurable() {
    let twin = twin(64, 48, CameraMode::Rendered);
    let f = twin
        .camera("kinect")
        .unwrap()
        .next_frame(Duration::from_secs(1))
        .unwrap();
    assert_eq!(
        (f.color.width, f.color.height, f.color.data.len()),
        (64, 48, 64 * 48 * 3)
    );
    assert_eq!(f.depth.unwrap().data.len(), 64 * 48);
}

#[test]
fn oracle_reports_true_positions_without_rendering() {
    let twin = twin(640, 480, CameraMode::Oracle);
    let cam = twin.camera("kinect").unwrap();
    let e = cam.next_frame(Duration::from_secs(1)).unwrap_err();
    assert!(matches!(e, HalError::Unsupported { .. }), "{e}");
    twin.add_hand("alice", [0.9, -0.2, 0.0]).unwrap();
    twin.advance(Duration::from_millis(50));
    let view = cam.oracle();
    assert_eq!(view.stamp, twin.now());
    let (hand, seen) = &view.hands[0];
    assert_eq!(hand, "alice");
    assert_eq!(seen.world, [0.9, -0.2, 0.0]);
    let box_pos = twin.object_pose("red_box").unwrap().position;
    let (_, seen_box) = &view.objects[0];
    assert_eq!(seen_box.world, box_pos);
    // The optical frame: the table centre the camera looks at is straight ahead.
    let c = cam.see(twin.scene().table.top_center);
    let spec = CameraSpec::default();
    let range = (0..3)
        .map(|k| (spec.position[k] - spec.look_at[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        c.optical[0].abs() < 1e-9 && c.optical[1].abs() < 1e-9,
        "{:?}",
        c.optical
    );
    assert!((c.optical[2] - range).abs() < 1e-9);
    let (u, v) = c.pixel.unwrap();
    assert!((u - 319.5).abs() < 1e-6 && (v - 239.5).abs() < 1e-6);
    // The box is to the robot's left (+y): seen from across the table that is image right.
    let (u_box, _) = seen_box.pixel.unwrap();
    assert!(u_box > 319.5, "{u_box}");
    // Something behind the camera has no pixel.
    assert_eq!(cam.see([3.0, 0.0, 0.8]).pixel, None);
}

/// Baxter's own cameras ride on their URDF links: the hand camera's optical frame is the
/// `left_hand_camera` link (z forward), it moves with the arm, and it renders.
#[test]
fn a_hand_camera_rides_on_its_link_and_renders() {
    let mut s = scene(320, 240);
    s.cameras.push(CameraSpec::baxter("left_hand_camera"));
    s.cameras.push(CameraSpec::baxter("head_camera"));
    let twin = MujocoTwin::new(
        s,
        &teamtree_urdf::baxter(),
        &teamtree_urdf::BAXTER_ARMS,
        CameraMode::Rendered,
    )
    .expect("scene with Baxter's cameras");
    let cam = twin.camera("left_hand_camera").expect("hand camera");
    let link = twin.link_pose("left_hand_camera").expect("link");
    let (origin, r) = cam.optical_pose();
    for k in 0..3 {
        assert!(
            (origin[k] - link.position[k]).abs() < 1e-9,
            "{origin:?} vs {link:?}"
        );
    }
    // Optical z is the link's z.
    let z = r.column(2);
    let [w, x, y, qz] = link.quaternion;
    // Third column of the rotation of the unit quaternion (w, x, y, z).
    let lz = [
        2.0 * (x * qz + w * y),
        2.0 * (y * qz - w * x),
        1.0 - 2.0 * (x * x + y * y),
    ];
    for k in 0..3 {
        assert!(
            (z[k] - lz[k]).abs() < 1e-6,
            "optical z {z:?}, link z {lz:?}"
        );
    }
    let f = cam.render_now().expect("renders");
    assert_eq!((f.color.width, f.color.height), (320, 200));
    assert_eq!(f.frame_id, "left_hand_camera_rgb_optical_frame");
    // The arm moves: so does the camera.
    let arm = twin.arm("left").expect("arm");
    let mut q = teamtree_hal::Arm::joint_state(arm.as_ref())
        .expect("q")
        .positions;
    q[0] += 0.4;
    let t = teamtree_hal::JointTrajectory {
        joint_names: teamtree_hal::Arm::joint_names(arm.as_ref()),
        points: vec![teamtree_hal::TrajectoryPoint {
            time_from_start: Duration::from_millis(500),
            positions: q,
            velocities: vec![],
            accelerations: vec![],
        }],
    };
    teamtree_hal::Arm::send_trajectory(arm.as_ref(), t).expect("accepted");
    twin.advance(Duration::from_secs(1));
    let (moved, _) = cam.optical_pose();
    let d: f64 = (0..3)
        .map(|k| (moved[k] - origin[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d > 0.05, "the hand camera moved {d} m");
    assert!(twin
        .camera("head_camera")
        .expect("head")
        .render_now()
        .is_ok());
}
