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
