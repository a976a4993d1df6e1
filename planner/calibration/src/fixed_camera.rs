//! A fixed camera from a board lying at a known place: the board's marker corners are found in
//! several live frames (OpenCV ArUco), each corner's pixel averaged over the frames it was seen
//! in, and paired with where that corner is in the parent frame (the table). The result is a
//! [`CameraObservations`] with `markers`, solved by PnP in `calibrate_camera`.

use std::collections::BTreeMap;
use std::time::Duration;

use teamtree_hal::{Camera, CameraIntrinsics};
use teamtree_kinematics::calibrate::{CameraObservations, Intrinsics, MarkerObservation};
use teamtree_kinematics::nalgebra::{Isometry3, Point3};
use teamtree_perception::{BoardDetector, BoardView};

use crate::CalibrationError;

/// The board and where it lies.
#[derive(Debug, Clone)]
pub struct PlacedBoard {
    /// The board frame's pose in `parent` (see `teamtree_perception::BoardSpec` for the frame).
    pub pose: Isometry3<f64>,
    pub parent: String,
}

/// How many frames to take and how many of the board's markers each must show.
#[derive(Debug, Clone, Copy)]
pub struct Sampling {
    pub frames: usize,
    pub min_markers: usize,
    /// Longest wait for one frame.
    pub frame_timeout: Duration,
}

impl Default for Sampling {
    fn default() -> Self {
        Sampling {
            frames: 10,
            min_markers: 3,
            frame_timeout: Duration::from_secs(5),
        }
    }
}

/// What the frames gave.
#[derive(Debug, Clone)]
pub struct FixedCameraViews {
    pub observations: CameraObservations,
    /// Frames in which the board was found, of those taken.
    pub frames_used: usize,
    pub frames_taken: usize,
    /// The board's markers seen, by id, in how many frames.
    pub seen: BTreeMap<i32, usize>,
    /// The intrinsics of the frames (from CameraInfo).
    pub camera_info: CameraIntrinsics,
    /// The board views themselves (for intrinsics from the board, or a check image).
    pub views: Vec<BoardView>,
}

/// The intrinsics of `k` in the solver's form.
pub fn intrinsics_of(k: &CameraIntrinsics) -> Intrinsics {
    Intrinsics {
        fx: k.fx,
        fy: k.fy,
        cx: k.cx,
        cy: k.cy,
    }
}

/// Board views of `sampling.frames` live frames of `camera`.
pub fn board_views(
    camera: &dyn Camera,
    detector: &BoardDetector,
    sampling: &Sampling,
    mut progress: impl FnMut(usize),
) -> Result<(Vec<BoardView>, CameraIntrinsics, usize), CalibrationError> {
    let mut views = Vec::new();
    let mut last_error = None;
    let mut k = None;
    for i in 0..sampling.frames.max(1) {
        let frame = camera.next_frame(sampling.frame_timeout)?;
        k = Some(frame.intrinsics);
        match detector.detect(&frame, sampling.min_markers) {
            Ok(v) => views.push(v),
            Err(e) => last_error = Some(e),
        }
        progress(i + 1);
    }
    let Some(k) = k else {
        return Err(CalibrationError::TooFew {
            what: format!("frames from camera '{}'", camera.name()),
            got: 0,
            needed: 1,
            hint: "is the camera publishing?".into(),
        });
    };
    if views.is_empty() {
        return Err(match last_error {
            Some(e) => e.into(),
            None => CalibrationError::TooFew {
                what: "frames showing the board".into(),
                got: 0,
                needed: 1,
                hint: "bring the board into view".into(),
            },
        });
    }
    Ok((views, k, sampling.frames.max(1)))
}

/// Observe `board` with the fixed `camera` over several frames.
pub fn observe_fixed_camera(
    camera: &dyn Camera,
    detector: &BoardDetector,
    board: &PlacedBoard,
    frame: &str,
    sampling: &Sampling,
    progress: impl FnMut(usize),
) -> Result<FixedCameraViews, CalibrationError> {
    let (views, k, taken) = board_views(camera, detector, sampling, progress)?;
    let observations = averaged(&views, board, frame, intrinsics_of(&k));
    let mut seen = BTreeMap::new();
    for v in &views {
        for id in &v.ids {
            *seen.entry(*id).or_insert(0) += 1;
        }
    }
    Ok(FixedCameraViews {
        observations,
        frames_used: views.len(),
        frames_taken: taken,
        seen,
        camera_info: k,
        views,
    })
}

/// A board corner by its place on the board, to 0.1 mm (corners are distinct by construction).
pub(crate) fn corner_key(p: &[f64; 3]) -> (i64, i64) {
    ((p[0] * 1e4).round() as i64, (p[1] * 1e4).round() as i64)
}

/// A board corner by its place on the board (0.1 mm), with that place, the sum of its pixels
/// and how many views saw it.
type CornerSums = BTreeMap<(i64, i64), ([f64; 3], [f64; 2], usize)>;

/// Each board corner seen in at least half the views, its pixel averaged over them.
pub fn averaged(
    views: &[BoardView],
    board: &PlacedBoard,
    frame: &str,
    intrinsics: Intrinsics,
) -> CameraObservations {
    let key = corner_key;
    let mut sums = CornerSums::new();
    for v in views {
        for (p, px) in v.points.iter().zip(&v.pixels) {
            let e = sums.entry(key(p)).or_insert((*p, [0.0; 2], 0));
            e.1[0] += px[0];
            e.1[1] += px[1];
            e.2 += 1;
        }
    }
    let need = views.len().div_ceil(2).max(1);
    let markers = sums
        .values()
        .filter(|(_, _, n)| *n >= need)
        .map(|(p, sum, n)| {
            let at = board.pose * Point3::from(*p);
            MarkerObservation {
                id: Some(format!("board [{:.3}, {:.3}]", p[0], p[1])),
                position: [at.x, at.y, at.z],
                pixel: [sum[0] / *n as f64, sum[1] / *n as f64],
            }
        })
        .collect();
    CameraObservations {
        frame: frame.to_string(),
        parent: board.parent.clone(),
        intrinsics,
        markers: Some(markers),
        target: None,
        views: None,
        noise: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(pixels: &[[f64; 2]]) -> BoardView {
        BoardView {
            ids: vec![0],
            points: vec![
                [0.0, 0.0, 0.0],
                [0.1, 0.0, 0.0],
                [0.1, -0.1, 0.0],
                [0.0, -0.1, 0.0],
            ][..pixels.len()]
                .to_vec(),
            pixels: pixels.to_vec(),
        }
    }

    #[test]
    fn corners_are_averaged_over_the_views_that_saw_them_and_placed_on_the_table() {
        let views = [
            view(&[[10.0, 20.0], [30.0, 20.0], [30.0, 40.0], [10.0, 40.0]]),
            view(&[[12.0, 22.0], [32.0, 22.0], [32.0, 42.0]]),
            view(&[[11.0, 21.0]]),
        ];
        let board = PlacedBoard {
            pose: Isometry3::translation(0.2, 0.0, 0.0),
            parent: "table".into(),
        };
        let k = Intrinsics {
            fx: 300.0,
            fy: 300.0,
            cx: 160.0,
            cy: 120.0,
        };
        let obs = averaged(&views, &board, "kinect", k);
        let m = obs.markers.expect("markers");
        // The fourth corner was seen in 1 of 3 views (fewer than half): left out.
        assert_eq!(m.len(), 3);
        let first = m
            .iter()
            .find(|o| (o.position[0] - 0.2).abs() < 1e-12 && o.position[1].abs() < 1e-12)
            .expect("the first corner, moved onto the table");
        assert_eq!(first.pixel, [11.0, 21.0]);
        assert_eq!(obs.parent, "table");
        assert_eq!(obs.frame, "kinect");
    }
}
