//! Per-frame timing of the perception pipelines on synthetic frames.

use std::time::Instant;

use serde::Serialize;

use crate::synth::{bench_frame, draw_marker};
use crate::{
    BlobSpec, ColorBlobTracker, HandConfig, HandDetector, MarkerDetector, MarkerDictionary,
    PerceptionError,
};
use teamtree_kinematics::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Milliseconds per frame over `frames` runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchFigures {
    pub pipeline: &'static str,
    pub width: u32,
    pub height: u32,
    pub frames: usize,
    pub median_ms: f64,
    pub p90_ms: f64,
    pub mean_ms: f64,
}

/// Limit OpenCV's own thread pool (1 = one core, as the benchmark goals are stated).
pub fn set_opencv_threads(n: i32) -> Result<(), PerceptionError> {
    opencv::core::set_num_threads(n).map_err(|source| PerceptionError::OpenCv {
        stage: "set threads",
        source,
    })
}

fn figures(pipeline: &'static str, width: u32, height: u32, mut ms: Vec<f64>) -> BenchFigures {
    ms.sort_by(f64::total_cmp);
    let n = ms.len().max(1);
    let at = |q: f64| {
        ms.get(((n - 1) as f64 * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    BenchFigures {
        pipeline,
        width,
        height,
        frames: ms.len(),
        median_ms: at(0.5),
        p90_ms: at(0.9),
        mean_ms: ms.iter().sum::<f64>() / n as f64,
    }
}

fn time<T>(
    frames: usize,
    mut f: impl FnMut() -> Result<T, PerceptionError>,
) -> Result<Vec<f64>, PerceptionError> {
    // Warm up buffers once.
    f()?;
    let mut ms = Vec::with_capacity(frames);
    for _ in 0..frames {
        let t = Instant::now();
        std::hint::black_box(f()?);
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(ms)
}

/// Hand detection, color-blob tracking of two objects and ArUco detection, each on its own,
/// at `width`×`height`.
pub fn bench_all(
    width: u32,
    height: u32,
    frames: usize,
    hand: HandConfig,
) -> Result<Vec<BenchFigures>, PerceptionError> {
    let mut frame = bench_frame(width, height)?;
    let mut detector = HandDetector::new(hand)?;
    let hand_ms = time(frames, || detector.detect(&frame))?;
    let mut tracker = ColorBlobTracker::new(vec![
        BlobSpec {
            object: "red_cup".into(),
            hsv_low: [170, 120, 70],
            hsv_high: [10, 255, 255],
            min_area_px: 50.0,
        },
        BlobSpec {
            object: "blue_box".into(),
            hsv_low: [100, 120, 70],
            hsv_high: [130, 255, 255],
            min_area_px: 50.0,
        },
    ])?;
    let blob_ms = time(frames, || tracker.observe(&frame))?;
    // Facing the camera (pi about x), tilted a little.
    let pose = Isometry3::from_parts(
        Translation3::new(0.1, 0.05, 0.8),
        UnitQuaternion::from_euler_angles(0.3, 0.2, 0.0)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    draw_marker(&mut frame, MarkerDictionary::Dict4x4_50, 7, 0.1, &pose)?;
    let markers = MarkerDetector::new(MarkerDictionary::Dict4x4_50, 0.1)?;
    let marker_ms = time(frames, || markers.detect(&frame))?;
    Ok(vec![
        figures("hand", width, height, hand_ms),
        figures("blobs(2)", width, height, blob_ms),
        figures("aruco", width, height, marker_ms),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bench_frame_holds_what_each_pipeline_looks_for() {
        let mut f = bench_frame(640, 480).expect("draw");
        let h = HandDetector::new(HandConfig::default())
            .expect("valid")
            .detect(&f)
            .expect("ok")
            .expect("the bench hand");
        // Hand disk at (20s, 12s) with s = 10. The wooden box is skin-colored in YCrCb too (as
        // wood is in real scenes) but smaller; the glare and the blue/red objects are not skin.
        assert!((h.pixel.0 - 200.0).abs() < 0.5 && (h.pixel.1 - 120.0).abs() < 0.5);
        assert_eq!(h.candidates, 2);
        let pose = Isometry3::from_parts(
            Translation3::new(0.1, 0.05, 0.8),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        draw_marker(&mut f, MarkerDictionary::Dict4x4_50, 7, 0.1, &pose).expect("draw");
        let m = MarkerDetector::new(MarkerDictionary::Dict4x4_50, 0.1)
            .expect("valid")
            .detect(&f)
            .expect("ok");
        assert_eq!(m.iter().map(|m| m.id).collect::<Vec<_>>(), [7]);
        let figs = bench_all(320, 240, 3, HandConfig::default()).expect("runs");
        let names: Vec<&str> = figs.iter().map(|f| f.pipeline).collect();
        assert_eq!(names, ["hand", "blobs(2)", "aruco"]);
        assert!(figs
            .iter()
            .all(|f| f.frames == 3 && f.median_ms <= f.p90_ms));
    }
}
