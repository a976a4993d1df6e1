//! `teamtree bench intent --twin [--render]`: reaches on the MuJoCo twin. Each reach builds a
//! scene with 4–6 objects at seeded random places on the table, puts the simulated person's
//! hand off the table's far edge and sends it (a mocap body moving in a straight line at a
//! person's speed) to one of them. Every camera frame the intent tracker gets the hand's
//! table-frame position: with `--render`, from the rendered colour + depth through the
//! `HandDetector` and the camera's pose; otherwise the twin's true hand position. Recorded:
//! the first object marked Started and the fraction of the reach distance the hand had
//! covered by then.

use crate::commands::CliError;
use std::time::{Duration, Instant};

use indicatif::ProgressBar;
use teamtree_hal::Camera;
use teamtree_intent::reach::ReachSummary;
use teamtree_intent::{IntentConfig, IntentTracker};
use teamtree_mujoco::{CameraMode, CameraSpec, MujocoTwin, ObjectSpec, SceneSpec, Shape};
use teamtree_perception::{HandConfig, HandDetector};
use teamtree_runtime::Rng;

/// The twin reach experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwinReachConfig {
    pub reaches: usize,
    pub seed: u64,
    pub min_objects: usize,
    pub max_objects: usize,
    /// Objects at least this far apart (metres, table plane).
    pub min_separation: f64,
    /// The hand's speed, m/s.
    pub hand_speed: f64,
    /// Camera frames per second (one intent update each).
    pub fps: f64,
    /// Rendered camera + hand detector (true) or the twin's true hand position (false).
    pub render: bool,
    pub width: u32,
    pub height: u32,
}

impl Default for TwinReachConfig {
    fn default() -> Self {
        TwinReachConfig {
            reaches: 100,
            seed: 7,
            min_objects: 4,
            max_objects: 6,
            min_separation: 0.12,
            hand_speed: 0.5,
            fps: 30.0,
            render: false,
            width: 320,
            height: 240,
        }
    }
}

/// One reach on the twin.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinReachOutcome {
    pub target: String,
    pub objects: usize,
    pub inferred: Option<String>,
    /// Fraction of the start-to-target distance the true hand had covered at inference.
    pub fraction: Option<f64>,
    /// Camera frames processed, and those in which the hand was found (all, without render).
    pub frames: usize,
    pub hand_frames: usize,
}

/// Colors far from skin (the hand detector looks for skin).
const PALETTE: [[f64; 4]; 6] = [
    [0.85, 0.05, 0.05, 1.0],
    [0.05, 0.1, 0.85, 1.0],
    [0.05, 0.7, 0.1, 1.0],
    [0.9, 0.9, 0.05, 1.0],
    [0.05, 0.8, 0.8, 1.0],
    [0.5, 0.05, 0.8, 1.0],
];

/// Where the objects go, in the table frame: the half of the table nearer the robot and the
/// middle, within both arms' reach.
const AREA_X: (f64, f64) = (-0.25, 0.2);
const AREA_Y: (f64, f64) = (-0.45, 0.45);

fn scene(rng: &mut Rng, cfg: &TwinReachConfig) -> SceneSpec {
    let span = cfg.max_objects.saturating_sub(cfg.min_objects) + 1;
    let n = cfg.min_objects + rng.below(span);
    let mut objects: Vec<ObjectSpec> = Vec::with_capacity(n);
    let mut tries = 0;
    while objects.len() < n && tries < 10_000 {
        tries += 1;
        let p = [
            rng.range_f64(AREA_X.0, AREA_X.1),
            rng.range_f64(AREA_Y.0, AREA_Y.1),
            0.0,
        ];
        let far = objects.iter().all(|o| {
            ((p[0] - o.position[0]).powi(2) + (p[1] - o.position[1]).powi(2)).sqrt()
                >= cfg.min_separation
        });
        if far {
            let k = objects.len();
            let shape = if k % 2 == 0 {
                Shape::Cylinder {
                    radius: 0.03,
                    height: 0.1,
                }
            } else {
                Shape::Box {
                    size: [0.06, 0.06, 0.06],
                }
            };
            objects.push(ObjectSpec::new(
                &format!("object{k}"),
                shape,
                PALETTE[k % PALETTE.len()],
                p,
            ));
        }
    }
    SceneSpec {
        objects,
        cameras: vec![CameraSpec {
            width: cfg.width,
            height: cfg.height,
            ..CameraSpec::default()
        }],
        ..SceneSpec::default()
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// One reach on a fresh twin.
pub fn twin_reach(
    rng: &mut Rng,
    cfg: &TwinReachConfig,
    intent: IntentConfig,
) -> Result<TwinReachOutcome, CliError> {
    let spec = scene(rng, cfg);
    let target_index = rng.below(spec.objects.len().max(1));
    let mode = if cfg.render {
        CameraMode::Rendered
    } else {
        CameraMode::Oracle
    };
    let twin = MujocoTwin::new(
        spec.clone(),
        &teamtree_urdf::baxter(),
        &teamtree_urdf::BAXTER_ARMS,
        mode,
    )
    .map_err(CliError::runtime_in("twin"))?;
    let cam = twin
        .camera(&CameraSpec::default().name)
        .map_err(CliError::runtime)?;
    let frame_dt = Duration::from_secs_f64(1.0 / cfg.fps);
    let timeout = Duration::from_secs(1);
    // Let the objects settle on the table; the empty scene's depth is the detector's
    // background.
    twin.advance(Duration::from_millis(200));
    let mut detector = HandDetector::new(HandConfig::default()).map_err(CliError::runtime)?;
    let table_cam = cam.table_from_camera(&spec.table);
    if cfg.render {
        let empty = cam.next_frame(timeout).map_err(CliError::runtime)?;
        let depth = empty
            .depth
            .as_ref()
            .ok_or("the rendered camera gave no depth")?;
        detector.set_background(depth).map_err(CliError::runtime)?;
    }
    let objects: Vec<(String, [f64; 3])> = spec
        .objects
        .iter()
        .map(|o| {
            let p = twin
                .object_pose(&o.name)
                .map_err(CliError::runtime)?
                .position;
            Ok((o.name.clone(), spec.world_to_table(p)))
        })
        .collect::<Result<_, CliError>>()?;
    let (target_name, target_centre) = objects
        .get(target_index)
        .cloned()
        .ok_or("no objects were placed")?;
    // The palm ends at the object's centre, where a grasp closes (the hand collides with
    // nothing; it would weld the object there).
    let goal = target_centre;
    // The person stands past the table's far edge (table x = +0.4), hand raised.
    let start = [0.5, rng.range_f64(-0.3, 0.3), 0.25];
    let total = dist(start, goal);
    twin.add_hand("person", spec.table_to_world(start))
        .map_err(CliError::runtime)?;
    twin.set_hand_target("person", spec.table_to_world(goal), cfg.hand_speed)
        .map_err(CliError::runtime)?;
    let mut tracker = IntentTracker::new(&objects, intent).map_err(CliError::runtime)?;
    let mut out = TwinReachOutcome {
        target: target_name,
        objects: objects.len(),
        inferred: None,
        fraction: None,
        frames: 0,
        hand_frames: 0,
    };
    // Until inference, or a few frames after the hand has arrived.
    let max_frames = ((total / cfg.hand_speed) * cfg.fps).ceil() as usize + 5;
    for _ in 0..max_frames {
        twin.advance(frame_dt);
        let truth = spec.world_to_table(twin.hand_position("person").map_err(CliError::runtime)?);
        out.frames += 1;
        let seen = if cfg.render {
            let frame = cam.next_frame(timeout).map_err(CliError::runtime)?;
            detector
                .detect(&frame)
                .map_err(CliError::runtime)?
                .and_then(|h| h.point_in(&table_cam))
        } else {
            Some(truth)
        };
        let Some(hand) = seen else {
            continue;
        };
        out.hand_frames += 1;
        let statuses = tracker.try_update(hand).map_err(CliError::runtime)?;
        if let Some(s) = statuses.iter().find(|s| s.started) {
            out.inferred = Some(s.object.clone());
            out.fraction = Some(if total > 0.0 {
                (dist(start, truth) / total).min(1.0)
            } else {
                1.0
            });
            break;
        }
    }
    Ok(out)
}

fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted.get(i.min(sorted.len() - 1)).copied()
}

/// Figures over outcomes, as the straight-line benchmark reports them.
pub fn summarize(outcomes: &[TwinReachOutcome]) -> ReachSummary {
    let mut fr: Vec<f64> = outcomes
        .iter()
        .filter(|o| o.inferred.as_deref() == Some(o.target.as_str()))
        .filter_map(|o| o.fraction)
        .collect();
    fr.sort_by(f64::total_cmp);
    let correct = fr.len();
    let none = outcomes.iter().filter(|o| o.inferred.is_none()).count();
    ReachSummary {
        reaches: outcomes.len(),
        correct,
        wrong: outcomes.len() - correct - none,
        none,
        median_fraction: quantile(&fr, 0.5),
        p90_fraction: quantile(&fr, 0.9),
        mean_fraction: (!fr.is_empty()).then(|| fr.iter().sum::<f64>() / fr.len() as f64),
    }
}

/// All reaches, seeded; the progress bar advances once per reach. Returns the outcomes and
/// the wall time.
pub fn run_twin_reaches(
    cfg: &TwinReachConfig,
    intent: IntentConfig,
    progress: &ProgressBar,
) -> Result<(Vec<TwinReachOutcome>, Duration), CliError> {
    if !(cfg.fps.is_finite() && cfg.fps > 0.0) {
        return Err(format!("--fps: {} is not a positive rate", cfg.fps).into());
    }
    if !(cfg.hand_speed.is_finite() && cfg.hand_speed > 0.0) {
        return Err(format!("--hand-speed: {} is not a positive speed", cfg.hand_speed).into());
    }
    if cfg.min_objects == 0 || cfg.min_objects > cfg.max_objects {
        return Err(format!(
            "objects: {}..={} is not a non-empty range",
            cfg.min_objects, cfg.max_objects
        )
        .into());
    }
    let t0 = Instant::now();
    let mut rng = Rng::new(cfg.seed);
    let mut outcomes = Vec::with_capacity(cfg.reaches);
    for _ in 0..cfg.reaches {
        outcomes.push(twin_reach(&mut rng, cfg, intent)?);
        progress.inc(1);
    }
    Ok((outcomes, t0.elapsed()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oracle_reaches_on_the_twin_are_inferred_right_and_repeat_with_the_seed() {
        let cfg = TwinReachConfig {
            reaches: 8,
            ..TwinReachConfig::default()
        };
        let bar = ProgressBar::hidden();
        let (outcomes, _) = run_twin_reaches(&cfg, IntentConfig::default(), &bar).expect("runs");
        assert_eq!(bar.position(), 8);
        let s = summarize(&outcomes);
        assert_eq!(s.reaches, 8);
        // The true hand heads straight for the object's centre: every reach is inferred right,
        // after the 5-sample Chance lead and before the hand gets there.
        assert_eq!(s.correct, 8, "{outcomes:?}");
        assert!(outcomes.iter().all(|o| (4..=6).contains(&o.objects)));
        assert!(outcomes.iter().all(|o| o.hand_frames == o.frames));
        assert!(outcomes
            .iter()
            .filter_map(|o| o.fraction)
            .all(|f| f > 0.05 && f < 0.6));
        let (again, _) = run_twin_reaches(&cfg, IntentConfig::default(), &bar).expect("runs");
        assert_eq!(outcomes, again);
        // A larger Chance lead infers the same objects, later in every reach.
        let strict = IntentConfig {
            started_lead: 10,
            ..IntentConfig::default()
        };
        let (late, _) = run_twin_reaches(&cfg, strict, &bar).expect("runs");
        for (a, b) in outcomes.iter().zip(&late) {
            assert_eq!((&a.target, &a.inferred), (&b.target, &b.inferred));
            assert!(b.fraction > a.fraction, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn bad_rates_and_ranges_are_refused() {
        let bar = ProgressBar::hidden();
        let bad = |cfg: TwinReachConfig| {
            run_twin_reaches(&cfg, IntentConfig::default(), &bar)
                .expect_err("refused")
                .to_string()
        };
        let d = TwinReachConfig::default();
        assert!(bad(TwinReachConfig { fps: 0.0, ..d }).contains("--fps"));
        assert!(bad(TwinReachConfig {
            hand_speed: f64::NAN,
            ..d
        })
        .contains("--hand-speed"));
        assert!(bad(TwinReachConfig {
            min_objects: 7,
            ..d
        })
        .contains("objects"));
    }
}
