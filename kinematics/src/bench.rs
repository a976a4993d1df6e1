//! Benchmarks callable from the CLI (`teamtree bench ik`): the TRAC-IK protocol for IK, and
//! Ruckig timing per trajectory.

use std::path::Path;
use std::time::{Duration, Instant};

use teamtree_urdf::RobotModel;

use crate::ik::IkOptions;
use crate::timing::{time_path, TimingConfig};
use crate::Rng;
use crate::{ArmKinematics, KinematicsError};

/// One arm's result of [`bench_ik`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkBenchLine {
    pub chain: String,
    pub samples: usize,
    pub successes: usize,
    /// Mean time over all attempts, failures included with the time they took (ms).
    pub mean_ms: f64,
    pub median_ms: f64,
}

impl IkBenchLine {
    pub fn success_percent(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            100.0 * self.successes as f64 / self.samples as f64
        }
    }
}

impl std::fmt::Display for IkBenchLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "ik {}: success {:.2}% mean {:.4} ms median {:.4} ms ({} samples)",
            self.chain,
            self.success_percent(),
            self.mean_ms,
            self.median_ms,
            self.samples
        )
    }
}

/// The arms a benchmark covers: Baxter's two arms, or every end-effector chain with at least
/// three joints of the URDF at `urdf`.
pub fn bench_arms(urdf: Option<&Path>) -> Result<Vec<ArmKinematics>, KinematicsError> {
    let (model, names): (RobotModel, Vec<String>) = match urdf {
        None => (
            teamtree_urdf::baxter(),
            teamtree_urdf::BAXTER_ARMS
                .iter()
                .map(|s| s.to_string())
                .collect(),
        ),
        Some(p) => {
            let m = RobotModel::from_urdf_file(p)?;
            let names = m
                .end_effector_chains(3)
                .into_iter()
                .map(|c| c.name)
                .collect();
            (m, names)
        }
    };
    if names.is_empty() {
        return Err(KinematicsError::InvalidConfig {
            what: "robot model".into(),
            reason: format!("'{}' has no chain with three or more joints", model.name()),
        });
    }
    names
        .iter()
        .map(|n| ArmKinematics::from_model(&model, n))
        .collect()
}

fn mean_median(times: &mut [f64]) -> (f64, f64) {
    if times.is_empty() {
        return (0.0, 0.0);
    }
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(f64::total_cmp);
    let m = times.len() / 2;
    let median = if 2 * m == times.len() {
        0.5 * (times[m - 1] + times[m])
    } else {
        times[m]
    };
    (mean, median)
}

/// TRAC-IK's protocol: `samples` random configurations within the limits, FK to a pose, solve
/// from the mid-limit seed with tolerance 1e-5 and a 5 ms timeout; success rate and mean and
/// median time over all attempts. `progress(chain, done, total)` is called every 100 samples.
pub fn bench_ik(
    urdf: Option<&Path>,
    samples: usize,
    seed: u64,
    progress: &mut dyn FnMut(&str, usize, usize),
) -> Result<Vec<IkBenchLine>, KinematicsError> {
    let arms = bench_arms(urdf)?;
    let mut lines = Vec::new();
    for arm in &arms {
        let mut rng = Rng::new(seed);
        let mid = arm.mid_limits();
        let mut times = Vec::with_capacity(samples);
        let mut successes = 0;
        for i in 0..samples {
            let q = arm.random_configuration(&mut rng);
            let target = arm.fk(&q)?;
            let opts = IkOptions {
                seed: rng.next_u64(),
                ..IkOptions::default()
            };
            let t0 = Instant::now();
            let r = arm.ik(&target, &mid, &opts);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            if r.is_ok() {
                successes += 1;
            }
            if (i + 1) % 100 == 0 || i + 1 == samples {
                progress(arm.name(), i + 1, samples);
            }
        }
        let (mean_ms, median_ms) = mean_median(&mut times);
        lines.push(IkBenchLine {
            chain: arm.name().to_string(),
            samples,
            successes,
            mean_ms,
            median_ms,
        });
    }
    Ok(lines)
}

/// One arm's result of [`bench_timing`].
#[derive(Debug, Clone, PartialEq)]
pub struct TimingBenchLine {
    pub chain: String,
    /// "rest-to-rest" (two configurations) or "via 1 waypoint" (three, passing the middle one).
    pub mode: String,
    pub samples: usize,
    /// Mean and median time to compute and sample one trajectory (ms).
    pub mean_ms: f64,
    pub median_ms: f64,
    /// Mean duration of the motions themselves (s).
    pub mean_motion_s: f64,
}

impl std::fmt::Display for TimingBenchLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "timing {} {}: mean {:.4} ms median {:.4} ms per trajectory incl. 100 Hz sampling (mean motion {:.2} s, {} samples)",
            self.chain, self.mode, self.mean_ms, self.median_ms, self.mean_motion_s, self.samples
        )
    }
}

/// Times `samples` random motions per arm and mode (rest-to-rest between two random
/// configurations within the limits, and through a third one on the way) with the default
/// [`TimingConfig`], and reports the cost of computing and sampling each trajectory.
pub fn bench_timing(
    urdf: Option<&Path>,
    samples: usize,
    seed: u64,
    progress: &mut dyn FnMut(&str, usize, usize),
) -> Result<Vec<TimingBenchLine>, KinematicsError> {
    let arms = bench_arms(urdf)?;
    let config = TimingConfig::default();
    let mut lines = Vec::new();
    for (arm, (mode, configs)) in arms
        .iter()
        .flat_map(|a| [(a, ("rest-to-rest", 2)), (a, ("via 1 waypoint", 3))])
    {
        let mut rng = Rng::new(seed);
        let mut times = Vec::with_capacity(samples);
        let mut motion = Duration::ZERO;
        for i in 0..samples {
            let path: Vec<Vec<f64>> = (0..configs)
                .map(|_| arm.random_configuration(&mut rng))
                .collect();
            let t0 = Instant::now();
            let traj = time_path(arm, &path, &config)?;
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            motion += traj.duration();
            if (i + 1) % 100 == 0 || i + 1 == samples {
                progress(arm.name(), i + 1, samples);
            }
        }
        let (mean_ms, median_ms) = mean_median(&mut times);
        let mean_motion_s = if samples == 0 {
            0.0
        } else {
            motion.as_secs_f64() / samples as f64
        };
        lines.push(TimingBenchLine {
            chain: arm.name().to_string(),
            mode: mode.to_string(),
            samples,
            mean_ms,
            median_ms,
            mean_motion_s,
        });
    }
    Ok(lines)
}

/// One PLACE's motion against what the limits allow ([`bench_place`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceBenchLine {
    pub chain: String,
    /// The default plan: along the path, the carry's corners rounded
    /// (`PickPlaceConfig::corner_radius`): stopping at the approach, grasp, place and retreat.
    pub rounded_s: f64,
    /// The bound for the rounded plan's path and its stops.
    pub rounded_lower_bound_s: f64,
    /// Stopping at every waypoint (approach, grasp, lift, transport, place, retreat), each
    /// straight leg timed along its path (`corner_radius: 0`).
    pub along_path_s: f64,
    /// The same stops, Ruckig through a waypoint every 4 cm of each leg (before `along_path`).
    pub waypoints_s: f64,
    /// Stopping only where the gripper acts (`PickPlaceConfig::blend`, off by default).
    pub blended_s: f64,
    /// No motion along the default plan's path with the same stops can be shorter: per
    /// motion, its slowest joint's rest-to-rest minimum time for its path length.
    pub lower_bound_s: f64,
    /// The same bound for the blended plan's path and its three motions.
    pub blended_lower_bound_s: f64,
}

impl std::fmt::Display for PlaceBenchLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "place {}: {:.2} s with rounded corners (lower bound {:.2} s, {:.0} %); {:.2} s stopping at every corner (lower bound {:.2} s for the same path and stops, {:.0} % of its speed), {:.2} s through waypoints, {:.2} s blended (bound {:.2} s); gripper waits not included",
            self.chain,
            self.rounded_s,
            self.rounded_lower_bound_s,
            100.0 * self.rounded_lower_bound_s / self.rounded_s.max(1e-9),
            self.along_path_s,
            self.lower_bound_s,
            100.0 * self.lower_bound_s / self.along_path_s.max(1e-9),
            self.waypoints_s,
            self.blended_s,
            self.blended_lower_bound_s,
        )
    }
}

/// The lower bound of [`crate::timing::path_lower_bound`] for `plan`'s path, one motion between
/// each pair of neighbouring `stops`.
fn bound_between(
    arm: &ArmKinematics,
    plan: &crate::PickPlacePlan,
    stops: &[Duration],
) -> Result<f64, KinematicsError> {
    let t = &plan.trajectory;
    let mut bound = 0.0;
    for w in stops.windows(2) {
        let path: Vec<Vec<f64>> = t
            .points
            .iter()
            .filter(|p| p.time_from_start >= w[0] && p.time_from_start <= w[1])
            .map(|p| p.positions.clone())
            .collect();
        bound += crate::timing::path_lower_bound(arm, &path, &TimingConfig::default())?;
    }
    Ok(bound)
}

/// One pick and place per Baxter arm from the tuck pose (the twins' start), an object 0.2 m
/// across the table from its target, with the default [`crate::PickPlaceConfig`] timing:
/// its duration along the path (the default), through waypoints, blended, and the lower
/// bounds of [`crate::timing::path_lower_bound`] for the default and the blended plan.
pub fn bench_place() -> Result<Vec<PlaceBenchLine>, KinematicsError> {
    use nalgebra::Isometry3;
    let model = teamtree_urdf::baxter();
    let table = Isometry3::translation(0.65, 0.0, -0.20);
    let mut lines = Vec::new();
    for (side, y, tuck) in [
        ("left", 0.2, [-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5]),
        ("right", -0.2, [0.08, -1.0, 1.19, 1.94, -0.67, 1.03, 0.5]),
    ] {
        let arm = ArmKinematics::from_model(&model, &format!("{side}_gripper"))?;
        let plan = |blend: bool, along_path: bool, corner_radius: f64| {
            crate::plan_pick_and_place(
                &arm,
                &table,
                &Isometry3::translation(0.05, y, 0.05),
                &Isometry3::translation(-0.05, y * 0.1, 0.05),
                &tuck,
                &crate::PickPlaceConfig {
                    blend,
                    along_path,
                    corner_radius,
                    ..crate::PickPlaceConfig::default()
                },
            )
        };
        let radius = crate::PickPlaceConfig::default().corner_radius;
        let rounded = plan(false, true, radius)?;
        let along = plan(false, true, 0.0)?;
        let waypoints = plan(false, false, 0.0)?;
        let blended = plan(true, false, 0.0)?;
        let stops_of = |p: &crate::PickPlacePlan, phases: &[crate::Phase]| {
            let mut stops: Vec<Duration> = std::iter::once(Duration::ZERO)
                .chain(
                    p.waypoints
                        .iter()
                        .filter(|w| phases.contains(&w.phase))
                        .map(|w| w.time),
                )
                .collect();
            stops.dedup();
            stops
        };
        use crate::Phase::*;
        let stops = stops_of(
            &along,
            &[Approach, Grasp, Lift, Transport, Place, Release, Retreat],
        );
        let rounded_stops = stops_of(&rounded, &[Approach, Grasp, Place, Release, Retreat]);
        let blended_stops = [
            Duration::ZERO,
            blended.grasp_time,
            blended.release_time,
            blended.trajectory.duration(),
        ];
        lines.push(PlaceBenchLine {
            chain: arm.name().to_string(),
            rounded_s: rounded.trajectory.duration().as_secs_f64(),
            rounded_lower_bound_s: bound_between(&arm, &rounded, &rounded_stops)?,
            along_path_s: along.trajectory.duration().as_secs_f64(),
            waypoints_s: waypoints.trajectory.duration().as_secs_f64(),
            blended_s: blended.trajectory.duration().as_secs_f64(),
            lower_bound_s: bound_between(&arm, &along, &stops)?,
            blended_lower_bound_s: bound_between(&arm, &blended, &blended_stops)?,
        });
    }
    Ok(lines)
}
