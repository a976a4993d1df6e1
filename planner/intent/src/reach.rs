//! Simulated reaches: a hand moving in a straight line, with noise, from a start to one of
//! several objects on a table. Measures how often and how early (fraction of the reach
//! distance covered) the intent system infers the right object.

use serde::Serialize;
use teamtree_runtime::Rng;

use crate::{IntentConfig, IntentError, IntentTracker};

/// The simulated scene and hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReachConfig {
    pub reaches: usize,
    pub min_objects: usize,
    pub max_objects: usize,
    /// Table area the objects are placed on (x, y in metres; z = 0), person at y < 0.
    pub table_x: (f64, f64),
    pub table_y: (f64, f64),
    /// Objects at least this far apart.
    pub min_separation: f64,
    /// Hand samples along a reach (camera frames).
    pub samples: usize,
    /// Gaussian noise on every hand coordinate (metres, one sigma).
    pub noise: f64,
    pub seed: u64,
}

impl Default for ReachConfig {
    fn default() -> ReachConfig {
        ReachConfig {
            reaches: 100,
            min_objects: 4,
            max_objects: 6,
            table_x: (-0.5, 0.5),
            table_y: (0.0, 0.6),
            min_separation: 0.12,
            samples: 30,
            noise: 0.01,
            seed: 7,
        }
    }
}

/// One reach's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReachOutcome {
    pub target: String,
    pub objects: usize,
    /// The first object marked Started, if any.
    pub inferred: Option<String>,
    /// Fraction of the start-to-object distance covered when Started was set.
    pub fraction: Option<f64>,
}

/// The figures over all reaches.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReachSummary {
    pub reaches: usize,
    pub correct: usize,
    pub wrong: usize,
    pub none: usize,
    /// Over the correct inferences: median and 90th percentile of the fraction covered.
    pub median_fraction: Option<f64>,
    pub p90_fraction: Option<f64>,
    pub mean_fraction: Option<f64>,
}

fn gauss(rng: &mut Rng) -> f64 {
    // Box-Muller.
    let u1 = rng.f64().max(1e-12);
    let u2 = rng.f64();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn scene(rng: &mut Rng, cfg: &ReachConfig) -> Vec<(String, [f64; 3])> {
    let span = cfg.max_objects.saturating_sub(cfg.min_objects) + 1;
    let n = cfg.min_objects + rng.below(span);
    let mut objects: Vec<(String, [f64; 3])> = Vec::with_capacity(n);
    let mut tries = 0;
    while objects.len() < n && tries < 10_000 {
        tries += 1;
        let p = [
            rng.range_f64(cfg.table_x.0, cfg.table_x.1),
            rng.range_f64(cfg.table_y.0, cfg.table_y.1),
            0.0,
        ];
        let far = objects.iter().all(|(_, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() >= cfg.min_separation
        });
        if far {
            objects.push((format!("object{}", objects.len()), p));
        }
    }
    objects
}

/// Run one simulated reach.
pub fn simulate_reach(
    rng: &mut Rng,
    cfg: &ReachConfig,
    intent: IntentConfig,
) -> Result<ReachOutcome, IntentError> {
    let objects = scene(rng, cfg);
    let target = rng.below(objects.len().max(1));
    let goal = objects.get(target).map(|o| o.1).unwrap_or([0.0; 3]);
    // The person's hand starts off the table on their side, raised.
    let start = [rng.range_f64(-0.3, 0.3), -0.25, 0.25];
    let mut tracker = IntentTracker::new(&objects, intent)?;
    let total = ((goal[0] - start[0]).powi(2)
        + (goal[1] - start[1]).powi(2)
        + (goal[2] - start[2]).powi(2))
    .sqrt();
    let mut inferred = None;
    let mut fraction = None;
    let samples = cfg.samples.max(1);
    for k in 0..=samples {
        let a = k as f64 / samples as f64;
        let mut h = [0.0; 3];
        for (i, hi) in h.iter_mut().enumerate() {
            *hi = start[i] + a * (goal[i] - start[i]) + cfg.noise * gauss(rng);
        }
        let statuses = tracker.try_update(h)?;
        if let Some(s) = statuses.iter().find(|s| s.started) {
            inferred = Some(s.object.clone());
            fraction = Some(if total > 0.0 { a } else { 1.0 });
            break;
        }
    }
    Ok(ReachOutcome {
        target: objects.get(target).map(|o| o.0.clone()).unwrap_or_default(),
        objects: objects.len(),
        inferred,
        fraction,
    })
}

fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    Some(sorted[i.min(sorted.len() - 1)])
}

/// Run `cfg.reaches` reaches and summarize.
pub fn run_reaches(
    cfg: &ReachConfig,
    intent: IntentConfig,
) -> Result<(ReachSummary, Vec<ReachOutcome>), IntentError> {
    let mut rng = Rng::new(cfg.seed);
    let mut outcomes = Vec::with_capacity(cfg.reaches);
    for _ in 0..cfg.reaches {
        outcomes.push(simulate_reach(&mut rng, cfg, intent)?);
    }
    let mut fr: Vec<f64> = outcomes
        .iter()
        .filter(|o| o.inferred.as_deref() == Some(o.target.as_str()))
        .filter_map(|o| o.fraction)
        .collect();
    fr.sort_by(f64::total_cmp);
    let correct = fr.len();
    let none = outcomes.iter().filter(|o| o.inferred.is_none()).count();
    let summary = ReachSummary {
        reaches: outcomes.len(),
        correct,
        wrong: outcomes.len() - correct - none,
        none,
        median_fraction: quantile(&fr, 0.5),
        p90_fraction: quantile(&fr, 0.9),
        mean_fraction: (!fr.is_empty()).then(|| fr.iter().sum::<f64>() / fr.len() as f64),
    };
    Ok((summary, outcomes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noiseless_reaches_are_all_inferred_right() {
        let cfg = ReachConfig {
            reaches: 50,
            noise: 0.0,
            ..ReachConfig::default()
        };
        let (s, outcomes) = run_reaches(&cfg, IntentConfig::default()).expect("valid");
        assert_eq!(s.reaches, 50);
        assert_eq!(s.correct, 50, "{outcomes:?}");
        assert!(outcomes.iter().all(|o| (4..=6).contains(&o.objects)));
        // Started needs 5 counted samples of 30: never before 1/6 of the way.
        assert!(
            s.median_fraction.is_some_and(|f| (0.16..0.5).contains(&f)),
            "{s:?}"
        );
    }

    #[test]
    fn noisy_runs_are_counted_consistently_and_repeat_with_the_seed() {
        let cfg = ReachConfig {
            noise: 0.02,
            ..ReachConfig::default()
        };
        let (s, outcomes) = run_reaches(&cfg, IntentConfig::default()).expect("valid");
        let (again, _) = run_reaches(&cfg, IntentConfig::default()).expect("valid");
        assert_eq!(s, again);
        assert_eq!(s.correct + s.wrong + s.none, 100);
        let right = outcomes
            .iter()
            .filter(|o| o.inferred.as_deref() == Some(o.target.as_str()))
            .count();
        assert_eq!(right, s.correct);
        assert!(outcomes
            .iter()
            .filter_map(|o| o.fraction)
            .all(|f| f > 0.0 && f <= 1.0));
    }
}
