//! Jerk-limited, time-optimal timing with Ruckig (rsruckig, a pure-Rust port): velocity limits
//! from the URDF, acceleration and jerk from [`TimingConfig`], sampled into a
//! [`JointTrajectory`].

use std::time::Duration;

use rsruckig::prelude::*;
use teamtree_hal::{HalError, JointTrajectory, TrajectoryPoint};

use crate::{ArmKinematics, KinematicsError};

/// Kinematic limits beyond the URDF's velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingConfig {
    /// Fraction of the URDF velocity limits to use, in (0, 1].
    pub velocity_scale: f64,
    /// Velocity for joints whose URDF gives none (continuous joints), rad/s or m/s.
    pub fallback_velocity: f64,
    /// Acceleration limit of every joint (rad/s^2 or m/s^2) unless `per_joint_acceleration`.
    pub acceleration: f64,
    /// Jerk limit of every joint (rad/s^3 or m/s^3) unless `per_joint_jerk`.
    pub jerk: f64,
    pub per_joint_acceleration: Option<Vec<f64>>,
    pub per_joint_jerk: Option<Vec<f64>>,
    /// Sample rate of the output (Hz); 100 Hz is what Baxter's joint command interface expects.
    pub sample_rate_hz: f64,
}

impl Default for TimingConfig {
    /// Conservative limits for a 7-DoF arm near people: 2 rad/s^2 and 10 rad/s^3 (Baxter's
    /// arm peaks near 4 rad/s^2), full URDF velocity, 100 Hz.
    fn default() -> Self {
        TimingConfig {
            velocity_scale: 1.0,
            fallback_velocity: 1.0,
            acceleration: 2.0,
            jerk: 10.0,
            per_joint_acceleration: None,
            per_joint_jerk: None,
            sample_rate_hz: 100.0,
        }
    }
}

impl TimingConfig {
    fn check(&self, n: usize) -> Result<(), KinematicsError> {
        let bad = |reason: String| KinematicsError::InvalidConfig {
            what: "timing config".into(),
            reason,
        };
        if !(self.velocity_scale > 0.0 && self.velocity_scale <= 1.0) {
            return Err(bad(format!(
                "velocity_scale {} must be in (0, 1]",
                self.velocity_scale
            )));
        }
        for (name, v) in [
            ("fallback_velocity", self.fallback_velocity),
            ("acceleration", self.acceleration),
            ("jerk", self.jerk),
            ("sample_rate_hz", self.sample_rate_hz),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(format!("{name} {v} must be positive")));
            }
        }
        for (name, per) in [
            ("per_joint_acceleration", &self.per_joint_acceleration),
            ("per_joint_jerk", &self.per_joint_jerk),
        ] {
            if let Some(p) = per {
                if p.len() != n {
                    return Err(bad(format!("{name} has {} values for {n} joints", p.len())));
                }
                if let Some(v) = p.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
                    return Err(bad(format!("{name} holds {v}, which is not positive")));
                }
            }
        }
        Ok(())
    }

    /// Acceleration limit of each of `n` joints.
    pub fn accelerations(&self, n: usize) -> Vec<f64> {
        self.per_joint_acceleration
            .clone()
            .unwrap_or_else(|| vec![self.acceleration; n])
    }

    /// Jerk limit of each of `n` joints.
    pub fn jerks(&self, n: usize) -> Vec<f64> {
        self.per_joint_jerk
            .clone()
            .unwrap_or_else(|| vec![self.jerk; n])
    }

    /// Velocity limit of each joint used for timing.
    pub fn velocities(&self, arm: &ArmKinematics) -> Vec<f64> {
        arm.limits()
            .iter()
            .map(|l| if l.velocity > 0.0 && l.velocity.is_finite() { l.velocity } else { self.fallback_velocity } * self.velocity_scale)
            .collect()
    }
}

/// Shortest time for one joint to travel `distance` from rest to rest within velocity `v`,
/// acceleration `a` and jerk `j` (the symmetric seven-phase profile): accelerating from rest
/// to a peak speed `vp` takes `vp/a + a/j` (or `2 sqrt(vp/j)` below `a^2/j`) and covers
/// `vp * t / 2`; the peak is `v` when the distance allows it, else found by bisection.
pub fn rest_to_rest_min_time(distance: f64, v: f64, a: f64, j: f64) -> f64 {
    let d = distance.abs();
    if d == 0.0 {
        return 0.0;
    }
    let t_acc = |vp: f64| {
        if vp >= a * a / j {
            vp / a + a / j
        } else {
            2.0 * (vp / j).sqrt()
        }
    };
    // Accelerate to vp and decelerate back: vp * t_acc(vp) in all.
    let covered = |vp: f64| vp * t_acc(vp);
    if covered(v) <= d {
        return 2.0 * t_acc(v) + (d - covered(v)) / v;
    }
    let (mut lo, mut hi) = (0.0, v);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if covered(mid) < d {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    2.0 * t_acc(hi)
}

/// A lower bound on the duration of any motion that follows `path` (joint configurations) from
/// rest to rest within `config`'s limits: each joint must at least cover its path length
/// (the sum of its changes between neighbouring points) from rest to rest; the slowest joint
/// bounds the motion.
pub fn path_lower_bound(
    arm: &ArmKinematics,
    path: &[Vec<f64>],
    config: &TimingConfig,
) -> Result<f64, KinematicsError> {
    let n = arm.dof();
    config.check(n)?;
    let v = config.velocities(arm);
    let a = config.accelerations(n);
    let j = config.jerks(n);
    let mut length = vec![0.0; n];
    for w in path.windows(2) {
        arm.check_len(&w[0])?;
        arm.check_len(&w[1])?;
        for k in 0..n {
            length[k] += (w[1][k] - w[0][k]).abs();
        }
    }
    Ok((0..n)
        .map(|k| rest_to_rest_min_time(length[k], v[k], a[k], j[k]))
        .fold(0.0, f64::max))
}

fn daov(v: &[f64]) -> DataArrayOrVec<f64, 0> {
    DataArrayOrVec::Heap(v.to_vec())
}

/// Times a path through `waypoints` (joint configurations; the first is the start, the motion
/// stops at the last and passes through the others without stopping) and samples it at
/// `config.sample_rate_hz`. The last sample is exactly at the end of the motion.
pub fn time_path(
    arm: &ArmKinematics,
    waypoints: &[Vec<f64>],
    config: &TimingConfig,
) -> Result<JointTrajectory, KinematicsError> {
    let n = arm.dof();
    config.check(n)?;
    let first = waypoints.first().ok_or_else(|| KinematicsError::Timing {
        reason: "no waypoints".into(),
    })?;
    let limits: Vec<&teamtree_hal::JointLimit> = arm.limits().iter().collect();
    for w in waypoints {
        arm.check_len(w)?;
    }
    teamtree_hal::limits::check_positions(&limits, waypoints.iter().map(Vec::as_slice))
        .map_err(KinematicsError::Limits)?;
    // Drop waypoints that repeat their predecessor: Ruckig needs distinct sections.
    let mut path: Vec<&Vec<f64>> = vec![first];
    for w in &waypoints[1..] {
        let prev = path[path.len() - 1];
        if w.iter().zip(prev).any(|(a, b)| (a - b).abs() > 1e-9) {
            path.push(w);
        }
    }
    let joint_names = arm.joint_names().to_vec();
    if path.len() == 1 {
        return Ok(JointTrajectory {
            joint_names,
            points: vec![TrajectoryPoint {
                time_from_start: Duration::ZERO,
                positions: first.clone(),
                velocities: vec![0.0; n],
                accelerations: vec![0.0; n],
            }],
        });
    }
    let dt = 1.0 / config.sample_rate_hz;
    let mut otg = Ruckig::<0, ThrowErrorHandler>::new(Some(n), dt);
    let mut input = InputParameter::<0>::new(Some(n));
    input.current_position = daov(path[0]);
    input.target_position = daov(path[path.len() - 1]);
    input.intermediate_positions = path[1..path.len() - 1].iter().map(|w| daov(w)).collect();
    input.max_velocity = daov(&config.velocities(arm));
    input.max_acceleration = daov(&config.accelerations(n));
    input.max_jerk = daov(&config.jerks(n));
    let big = 1e9;
    input.min_position = Some(daov(
        &arm.limits()
            .iter()
            .map(|l| l.lower.max(-big))
            .collect::<Vec<_>>(),
    ));
    input.max_position = Some(daov(
        &arm.limits()
            .iter()
            .map(|l| l.upper.min(big))
            .collect::<Vec<_>>(),
    ));
    let mut traj = Trajectory::<0>::new(Some(n));
    let result = otg
        .calculate(&input, &mut traj)
        .map_err(|e| KinematicsError::Timing {
            reason: e.to_string(),
        })?;
    if !matches!(result, RuckigResult::Working | RuckigResult::Finished) {
        return Err(KinematicsError::Timing {
            reason: format!("Ruckig returned {result:?}"),
        });
    }
    let duration = traj.get_duration();
    if !duration.is_finite() || duration < 0.0 {
        return Err(KinematicsError::Timing {
            reason: format!("Ruckig gave duration {duration}"),
        });
    }
    let mut p = DataArrayOrVec::<f64, 0>::new(Some(n), 0.0);
    let mut v = DataArrayOrVec::<f64, 0>::new(Some(n), 0.0);
    let mut a = DataArrayOrVec::<f64, 0>::new(Some(n), 0.0);
    let steps = (duration / dt).floor() as usize;
    let mut points = Vec::with_capacity(steps + 2);
    let mut sample = |t: f64, points: &mut Vec<TrajectoryPoint>| {
        traj.at_time(
            t,
            &mut Some(&mut p),
            &mut Some(&mut v),
            &mut Some(&mut a),
            &mut None,
            &mut None,
        );
        points.push(TrajectoryPoint {
            time_from_start: Duration::from_secs_f64(t),
            positions: p.to_vec(),
            velocities: v.to_vec(),
            accelerations: a.to_vec(),
        });
    };
    for k in 0..=steps {
        sample(k as f64 * dt, &mut points);
    }
    if duration - steps as f64 * dt > 1e-6 {
        sample(duration, &mut points);
    }
    // The end is exactly the target (at_time integrates; remove round-off).
    if let Some(last) = points.last_mut() {
        last.positions.clone_from(path[path.len() - 1]);
        last.velocities.fill(0.0);
        last.accelerations.fill(0.0);
    }
    Ok(JointTrajectory {
        joint_names,
        points,
    })
}

/// Appends `next` to `first`, shifting its times to start where `first` ends; `next`'s first
/// point is dropped when it repeats `first`'s last.
pub fn concat(first: &mut JointTrajectory, next: &JointTrajectory) {
    let offset = first.duration();
    let skip = match (first.points.last(), next.points.first()) {
        (Some(a), Some(b)) => a
            .positions
            .iter()
            .zip(&b.positions)
            .all(|(x, y)| (x - y).abs() < 1e-9),
        _ => false,
    };
    if first.joint_names.is_empty() {
        first.joint_names.clone_from(&next.joint_names);
    }
    let mut last = first.points.last().map(|p| p.time_from_start);
    for p in next.points.iter().skip(usize::from(skip)) {
        let mut p = p.clone();
        p.time_from_start += offset;
        if last.is_some_and(|l| p.time_from_start <= l) {
            p.time_from_start = last.unwrap_or_default() + Duration::from_millis(10);
        }
        last = Some(p.time_from_start);
        first.points.push(p);
    }
}

/// Checks every sample of `traj` against the arm's position and velocity limits (the same
/// rules as `teamtree_hal::SafeArm`, which the arm runs before it moves).
pub fn check_trajectory(
    arm: &ArmKinematics,
    traj: &JointTrajectory,
    config: &TimingConfig,
) -> Result<(), KinematicsError> {
    traj.validate(arm.name())?;
    if traj.joint_names != arm.joint_names() {
        return Err(KinematicsError::Limits(HalError::JointMismatch {
            device: arm.name().to_string(),
            expected: arm.joint_names().to_vec(),
            got: traj.joint_names.clone(),
        }));
    }
    let vmax = config.velocities(arm);
    let limits: Vec<&teamtree_hal::JointLimit> = arm.limits().iter().collect();
    teamtree_hal::limits::check_positions(
        &limits,
        traj.points.iter().map(|p| p.positions.as_slice()),
    )?;
    for (i, p) in traj.points.iter().enumerate() {
        for (j, _) in p.positions.iter().enumerate() {
            let l = &arm.limits()[j];
            if let Some(v) = p.velocities.get(j) {
                if v.abs() > vmax[j] * (1.0 + 1e-6) + 1e-9 {
                    return Err(HalError::VelocityExceeded {
                        joint: l.name.clone(),
                        point: i,
                        velocity: v.abs(),
                        limit: vmax[j],
                    }
                    .into());
                }
            }
        }
    }
    for (i, w) in traj.points.windows(2).enumerate() {
        let dt = (w[1].time_from_start - w[0].time_from_start).as_secs_f64();
        for (j, (a, b)) in w[0].positions.iter().zip(&w[1].positions).enumerate() {
            let v = (b - a).abs() / dt;
            if v > vmax[j] * 1.05 {
                let l = &arm.limits()[j];
                return Err(HalError::VelocityExceeded {
                    joint: l.name.clone(),
                    point: i,
                    velocity: v,
                    limit: vmax[j],
                }
                .into());
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use teamtree_urdf::baxter;

    fn left() -> ArmKinematics {
        ArmKinematics::from_model(&baxter(), "left_gripper").unwrap()
    }

    #[test]
    fn the_lower_bound_is_ruckigs_time_for_one_joint_and_below_it_for_a_path() {
        let arm = left();
        let cfg = TimingConfig::default();
        let a = vec![0.0, -0.5, 0.0, 1.0, 0.0, 0.5, -1.5];
        // One joint rest to rest: Ruckig is time-optimal, so the bound is its duration (the
        // velocity-limited s0 move and the acceleration-limited w2 move).
        for (k, to) in [(0, 1.5), (6, 1.5), (3, 1.1)] {
            let mut b = a.clone();
            b[k] = to;
            let t = time_path(&arm, &[a.clone(), b.clone()], &cfg).unwrap();
            let bound = path_lower_bound(&arm, &[a.clone(), b], &cfg).unwrap();
            assert!(
                (t.duration().as_secs_f64() - bound).abs() < 0.011,
                "joint {k}: ruckig {:?} bound {bound}",
                t.duration()
            );
        }
        // Through waypoints with several joints: never above what Ruckig achieves.
        let mut b = a.clone();
        b[0] = 0.8;
        b[3] = 1.6;
        let mut c = b.clone();
        c[1] = 0.2;
        c[0] = 0.2;
        let path = vec![a.clone(), b, c];
        let t = time_path(&arm, &path, &cfg).unwrap();
        assert!(path_lower_bound(&arm, &path, &cfg).unwrap() <= t.duration().as_secs_f64());
        assert_eq!(rest_to_rest_min_time(0.0, 1.0, 1.0, 1.0), 0.0);
    }

    #[test]
    fn single_joint_move_takes_the_time_optimal_duration() {
        let arm = left();
        let a = vec![0.0, -0.5, 0.0, 1.0, 0.0, 0.5, -1.5];
        let mut b = a.clone();
        b[6] = 1.5; // w2: 3 rad at v = 4, a = 2, j = 10 never reaches v: a-limited profile
        let mut c = a.clone();
        c[0] = 1.5; // s0: 1.5 rad at v = 1.5, a = 2, j = 10: T = d/v + v/a + a/j
        let cfg = TimingConfig::default();
        let t = time_path(&arm, &[a.clone(), c.clone()], &cfg).unwrap();
        let expected = 1.5 / 1.5 + 1.5 / 2.0 + 2.0 / 10.0;
        assert!(
            (t.duration().as_secs_f64() - expected).abs() < 1e-6,
            "{:?}",
            t.duration()
        );
        let t2 = time_path(&arm, &[a.clone(), b], &cfg).unwrap();
        // acceleration-limited: T = 2 sqrt(d / a) + a / j for a jerk-limited bang-bang with a reached
        let expected2 = {
            let (d, am, j): (f64, f64, f64) = (3.0, 2.0, 10.0);
            // profile: jerk up to a (a/j), hold, jerk down... symmetric; solve d = a t1 (t1 + a/j) with T = 2 t1 + 2 a/j
            let t1 = (-(am / j) + ((am / j).powi(2) + 4.0 * d / am).sqrt()) / 2.0;
            2.0 * t1 + 2.0 * am / j
        };
        assert!(
            (t2.duration().as_secs_f64() - expected2).abs() < 1e-3,
            "{:?} vs {expected2}",
            t2.duration()
        );
    }

    #[test]
    fn trajectory_is_sampled_at_100_hz_and_respects_every_limit() {
        let arm = left();
        let mut rng = crate::Rng::new(2);
        let cfg = TimingConfig::default();
        for _ in 0..20 {
            let path: Vec<Vec<f64>> = (0..3).map(|_| arm.random_configuration(&mut rng)).collect();
            let t = time_path(&arm, &path, &cfg).unwrap();
            check_trajectory(&arm, &t, &cfg).unwrap();
            assert_eq!(t.joint_names, arm.joint_names());
            assert_eq!(t.points[0].positions, path[0]);
            assert_eq!(t.points.last().unwrap().positions, path[2]);
            assert!(t.points[0].velocities.iter().all(|v| v.abs() < 1e-9));
            for w in t.points.windows(2).take(t.points.len() - 2) {
                assert_eq!(
                    w[1].time_from_start - w[0].time_from_start,
                    Duration::from_millis(10)
                );
            }
            let vmax = cfg.velocities(&arm);
            for p in &t.points {
                for (j, (v, a)) in p.velocities.iter().zip(&p.accelerations).enumerate() {
                    assert!(v.abs() <= vmax[j] + 1e-6);
                    assert!(a.abs() <= cfg.acceleration + 1e-6);
                }
            }
            // passes near the middle waypoint
            let closest = t
                .points
                .iter()
                .map(|p| {
                    p.positions
                        .iter()
                        .zip(&path[1])
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                })
                .fold(f64::INFINITY, f64::min);
            assert!(closest < 0.05, "closest approach to the waypoint {closest}");
        }
    }

    #[test]
    fn bad_inputs_are_rejected() {
        let arm = left();
        let q = arm.mid_limits();
        let mut out = q.clone();
        out[1] = 2.0; // s1 upper is 1.047
        assert!(matches!(
            time_path(&arm, &[q.clone(), out], &TimingConfig::default()),
            Err(KinematicsError::Limits(HalError::LimitExceeded { joint, .. })) if joint == "left_s1"
        ));
        let cfg = TimingConfig {
            jerk: 0.0,
            ..TimingConfig::default()
        };
        assert!(matches!(
            time_path(&arm, &[q.clone(), q.clone()], &cfg),
            Err(KinematicsError::InvalidConfig { .. })
        ));
        assert!(matches!(
            time_path(&arm, &[], &TimingConfig::default()),
            Err(KinematicsError::Timing { .. })
        ));
        let still = time_path(&arm, &[q.clone(), q.clone()], &TimingConfig::default()).unwrap();
        assert_eq!(still.points.len(), 1);
    }

    #[test]
    fn check_catches_a_too_fast_trajectory() {
        let arm = left();
        let cfg = TimingConfig::default();
        let a = arm.mid_limits();
        let mut b = a.clone();
        b[0] += 0.5;
        let mut t = time_path(&arm, &[a, b], &cfg).unwrap();
        let n = t.points.len();
        t.points.truncate(n / 2);
        let last = t.points.last().unwrap().clone();
        let mut jump = last.clone();
        jump.time_from_start += Duration::from_millis(10);
        jump.positions[0] += 0.1; // 10 rad/s
        jump.velocities.clear();
        jump.accelerations.clear();
        t.points.push(jump);
        assert!(matches!(
            check_trajectory(&arm, &t, &cfg),
            Err(KinematicsError::Limits(HalError::VelocityExceeded { joint, .. })) if joint == "left_s0"
        ));
    }

    #[test]
    fn concat_shifts_times_and_drops_the_repeated_point() {
        let arm = left();
        let cfg = TimingConfig::default();
        let a = arm.mid_limits();
        let mut b = a.clone();
        b[0] += 0.3;
        let mut t = time_path(&arm, &[a.clone(), b.clone()], &cfg).unwrap();
        let u = time_path(&arm, &[b, a.clone()], &cfg).unwrap();
        let (d1, n1, n2) = (t.duration(), t.points.len(), u.points.len());
        concat(&mut t, &u);
        assert_eq!(t.points.len(), n1 + n2 - 1);
        assert_eq!(t.duration(), d1 + u.duration());
        t.validate("left").unwrap();
        assert_eq!(t.points.last().unwrap().positions, a);
    }
}
