//! The calibration board: its geometry, its printed image found again by the detector, a frame
//! without it, and intrinsics from projected board views.

use teamtree_hal::{CameraIntrinsics, ColorEncoding, ColorImage, Frame, Time};
use teamtree_kinematics::nalgebra::{Isometry3, Point3, Vector3};
use teamtree_perception::synth::blank_frame;
use teamtree_perception::{
    intrinsics_from_board, BoardDetector, BoardSpec, BoardView, IntrinsicsFit, MarkerDictionary,
    PerceptionError,
};

#[test]
fn the_board_has_its_size_and_corners_where_the_image_draws_them() {
    let b = BoardSpec::default();
    let [w, h] = b.size();
    assert!(
        (w - 0.52).abs() < 1e-12 && (h - 0.40).abs() < 1e-12,
        "{w} {h}"
    );
    // Marker 0 top left, marker 3 top right, marker 11 bottom right.
    assert_eq!(b.corners(0).expect("on the board")[0], [-0.22, 0.16, 0.0]);
    let c3 = b.corners(3).expect("on the board");
    assert!((c3[1][0] - 0.22).abs() < 1e-12 && (c3[1][1] - 0.16).abs() < 1e-12);
    let c11 = b.corners(11).expect("on the board");
    assert!((c11[2][0] - 0.22).abs() < 1e-12 && (c11[2][1] + 0.16).abs() < 1e-12);
    assert_eq!(b.corners(12), None);
    assert_eq!(b.corners(-1), None);
    assert_eq!(b.all_corners().len(), 48);

    // The printed image, seen square-on by a camera whose pixels are the image's own: every
    // marker found, each corner where the geometry says (metres -> pixels at the print scale).
    // 1000 px/m would give 13.3-pixel bits: drawn at 975 (13-pixel bits) instead.
    assert!((b.pixels_per_metre(1000.0) - 975.0).abs() < 1e-9);
    let px_per_m = 1200.0;
    let (iw, ih, gray) = b.image(px_per_m).expect("image");
    assert_eq!((iw, ih), (624, 480));
    let mut data = Vec::with_capacity(gray.len() * 3);
    for g in &gray {
        data.extend([*g, *g, *g]);
    }
    let frame = Frame {
        stamp: Time::ZERO,
        frame_id: "print".into(),
        color: ColorImage {
            width: iw,
            height: ih,
            encoding: ColorEncoding::Bgr8,
            data,
        },
        depth: None,
        intrinsics: CameraIntrinsics {
            width: iw,
            height: ih,
            fx: 500.0,
            fy: 500.0,
            cx: 311.5,
            cy: 239.5,
        },
    };
    let view = BoardDetector::new(b)
        .expect("valid")
        .detect(&frame, 12)
        .expect("all 12 markers");
    assert_eq!(view.ids, (0..12).collect::<Vec<_>>());
    for (p, px) in view.points.iter().zip(&view.pixels) {
        // Board x right, y up; image u right, v down; pixel centres at integers, so a corner
        // (an edge between pixels) is half a pixel before the pixel's index.
        let u = (p[0] + w / 2.0) * px_per_m - 0.5;
        let v = (h / 2.0 - p[1]) * px_per_m - 0.5;
        assert!(
            (px[0] - u).abs() < 0.6 && (px[1] - v).abs() < 0.6,
            "corner {p:?} at {px:?}, want [{u}, {v}]"
        );
    }
}

#[test]
fn a_frame_without_the_board_says_how_many_markers_it_saw() {
    let frame = blank_frame(320, 240, [120, 120, 120], None);
    let e = BoardDetector::new(BoardSpec::default())
        .expect("valid")
        .detect(&frame, 3)
        .expect_err("no board");
    assert!(
        matches!(
            e,
            PerceptionError::BoardNotSeen {
                seen: 0,
                needed: 3,
                of: 12,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("bring the board into view"), "{e}");
}

#[test]
fn bad_boards_name_the_field() {
    let bad = |b: BoardSpec, field: &str| {
        let e = b.validate().expect_err(field);
        assert!(e.to_string().contains(field), "{field}: {e}");
    };
    bad(
        BoardSpec {
            markers: [0, 3],
            ..BoardSpec::default()
        },
        "board.markers",
    );
    bad(
        BoardSpec {
            marker_length: -0.1,
            ..BoardSpec::default()
        },
        "board.marker_length",
    );
    bad(
        BoardSpec {
            separation: f64::NAN,
            ..BoardSpec::default()
        },
        "board.separation",
    );
    // 4 x 3 markers from id 45 run past the 50 ids of 4x4_50.
    bad(
        BoardSpec {
            first_id: 45,
            dictionary: MarkerDictionary::Dict4x4_50,
            ..BoardSpec::default()
        },
        "board.first_id",
    );
}

/// The board's corners as a pinhole camera `k` at `camera_from_board` sees them.
fn projected(b: &BoardSpec, k: &CameraIntrinsics, camera_from_board: &Isometry3<f64>) -> BoardView {
    let points = b.all_corners();
    let pixels = points
        .iter()
        .map(|p| {
            let c = camera_from_board * Point3::from(*p);
            let (u, v) = k.project([c.x, c.y, c.z]).expect("in front");
            [u, v]
        })
        .collect();
    BoardView {
        ids: (0..12).collect(),
        points,
        pixels,
    }
}

#[test]
fn intrinsics_come_back_from_board_views() {
    let b = BoardSpec::default();
    let k = CameraIntrinsics {
        width: 640,
        height: 480,
        fx: 520.0,
        fy: 520.0,
        cx: 319.5,
        cy: 239.5,
    };
    // One oblique view fixes the focal length (principal point held at the centre).
    let oblique = Isometry3::new(Vector3::new(0.0, 0.0, 1.2), Vector3::x() * 0.6);
    let (got, rms) = intrinsics_from_board(
        &[projected(&b, &k, &oblique)],
        640,
        480,
        IntrinsicsFit::FocalOnly,
    )
    .expect("focal length");
    assert!((got.fx - 520.0).abs() < 0.5 && rms < 0.01, "{got:?} {rms}");
    // Several views from different directions fix fx, fy, cx, cy.
    let k2 = CameraIntrinsics {
        fx: 500.0,
        fy: 505.0,
        cx: 325.0,
        cy: 236.0,
        ..k
    };
    let views: Vec<BoardView> = [(0.5, 0.0), (-0.5, 0.1), (0.0, 0.5), (0.2, -0.5)]
        .iter()
        .map(|&(rx, ry)| {
            projected(
                &b,
                &k2,
                &Isometry3::new(Vector3::new(0.02, -0.01, 1.1), Vector3::new(rx, ry, 0.1)),
            )
        })
        .collect();
    let (got, _) =
        intrinsics_from_board(&views, 640, 480, IntrinsicsFit::Pinhole).expect("pinhole");
    for (a, want) in [
        (got.fx, 500.0),
        (got.fy, 505.0),
        (got.cx, 325.0),
        (got.cy, 236.0),
    ] {
        assert!((a - want).abs() < 0.5, "{got:?}");
    }
    let e =
        intrinsics_from_board(&views[..2], 640, 480, IntrinsicsFit::Pinhole).expect_err("2 views");
    assert!(e.to_string().contains("need 3"), "{e}");
}
