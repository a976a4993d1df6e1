//! Timing along a fixed path: the joint path of a straight Cartesian leg (IK points, equally
//! spaced) becomes a C2 curve q(s) (a natural cubic spline per joint through every point), and
//! the motion is one jerk-limited rest-to-rest profile s(t) along it.
//!
//! [`crate::timing::time_path`] lets Ruckig find each joint's motion through pass-through
//! waypoints: between them the joints move independently, so the tip leaves the straight line,
//! and every waypoint constrains the speed (a PLACE through a waypoint every 4 cm took 8.56 s;
//! through the legs' ends only 7.45 s, but then nothing keeps the descent straight). Here the
//! shape is fixed and only the speed along it is chosen, so the tip stays on the line the IK
//! solved and the speed is limited only by how fast the joints must turn for it.
//!
//! The joints' motion follows from the chain rule:
//!
//! ```text
//! velocity      q' s'
//! acceleration  q' s'' + q'' s'^2
//! jerk          q' s''' + 3 q'' s' s'' + q''' s'^3
//! ```
//!
//! A profile is made with limits on s from the largest |q'| of each joint (what a path
//! without curvature would allow, scaled down by a few grid factors), checked on dense
//! samples against every joint's velocity, acceleration and jerk limit with the curvature
//! terms, and stretched in time by the factor that brings the worst sample within its limit
//! (velocity scales with 1/k, acceleration 1/k^2, jerk 1/k^3: time scaling, as in Hollerbach
//! 1984). The shortest stretched profile of the grid is taken.
//!
//! One speed limit for the whole path is as slow as its hardest point: a carry whose corners
//! are rounded (`PickPlaceConfig::corner_radius`) turns fast only at the corners. Where the
//! best constant-limit profile needs stretching, profiles whose speed varies along the path
//! are tried too: the fastest speed within a share of the velocity and acceleration limits
//! with the curvature terms (numerical integration of time-optimal path parameterisation,
//! forward at the most acceleration, backward at the most deceleration, under each point's
//! speed limit, which also keeps q''' s'^3 within the jerk limit), smoothed by a moving
//! average of its speed (which bounds the jerk), checked on the same samples, and made again
//! with a lower speed limit around each sample that still needs a stretch. The shortest of
//! all, stretched, is taken: never slower than the constant-limit profiles.

use std::time::Duration;

use rsruckig::prelude::*;
use teamtree_hal::{JointTrajectory, TrajectoryPoint};

use crate::timing::TimingConfig;
use crate::{ArmKinematics, KinematicsError};

/// Fractions of the straight-path limits tried for the profile's speed, acceleration and jerk.
const GRID: [f64; 3] = [1.0, 0.7, 0.5];
/// Step of the dense check of a profile against the joints' limits (s).
const CHECK_DT: f64 = 0.002;

/// A natural cubic spline through equally spaced points (parameter 0..n-1), per joint.
struct Spline {
    points: Vec<Vec<f64>>,
    /// Second derivatives at the points, per point and joint.
    second: Vec<Vec<f64>>,
}

impl Spline {
    fn through(points: &[Vec<f64>]) -> Spline {
        let n = points.len();
        let dof = points[0].len();
        let mut second = vec![vec![0.0; dof]; n];
        if n > 2 {
            for k in 0..dof {
                let y: Vec<f64> = points.iter().map(|p| p[k]).collect();
                for (i, m) in natural_second_derivatives(&y).into_iter().enumerate() {
                    second[i][k] = m;
                }
            }
        }
        Spline {
            points: points.to_vec(),
            second,
        }
    }

    fn length(&self) -> f64 {
        (self.points.len() - 1) as f64
    }

    /// Piece index and local parameter in [0, 1] of `s`.
    fn locate(&self, s: f64) -> (usize, f64) {
        let s = s.clamp(0.0, self.length());
        let i = (s.floor() as usize).min(self.points.len() - 2);
        (i, s - i as f64)
    }

    /// Position and the first three derivatives of every joint at `s` (the third is constant
    /// on a piece).
    fn eval3(&self, s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let (i, _) = self.locate(s);
        let (q, d1, d2) = self.eval(s);
        let d3 = self.second[i + 1]
            .iter()
            .zip(&self.second[i])
            .map(|(b, a)| b - a)
            .collect();
        (q, d1, d2, d3)
    }

    /// Position, first and second derivative of every joint at `s`.
    fn eval(&self, s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (i, t) = self.locate(s);
        let (a, b) = (&self.points[i], &self.points[i + 1]);
        let (ma, mb) = (&self.second[i], &self.second[i + 1]);
        let u = 1.0 - t;
        let dof = a.len();
        let mut q = Vec::with_capacity(dof);
        let mut d1 = Vec::with_capacity(dof);
        let mut d2 = Vec::with_capacity(dof);
        for k in 0..dof {
            q.push(
                u * a[k] + t * b[k] + (u.powi(3) - u) * ma[k] / 6.0 + (t.powi(3) - t) * mb[k] / 6.0,
            );
            d1.push(
                b[k] - a[k] + (1.0 - 3.0 * u * u) * ma[k] / 6.0 + (3.0 * t * t - 1.0) * mb[k] / 6.0,
            );
            d2.push(u * ma[k] + t * mb[k]);
        }
        (q, d1, d2)
    }

    /// The largest |q'| of each joint over the path (the curvature terms are checked on the
    /// profile's samples, [`needed_stretch`]).
    fn slopes(&self) -> Vec<f64> {
        let dof = self.points[0].len();
        let mut c1 = vec![0.0f64; dof];
        for i in 0..self.points.len() - 1 {
            // q' is quadratic on a piece: its ends and where q'' = 0.
            let mut ts = vec![0.0, 1.0];
            for k in 0..dof {
                let (ma, mb) = (self.second[i][k], self.second[i + 1][k]);
                if (ma - mb).abs() > 1e-15 {
                    let t = ma / (ma - mb);
                    if (0.0..=1.0).contains(&t) {
                        ts.push(t);
                    }
                }
            }
            for t in ts {
                let (_, d1, _) = self.eval(i as f64 + t);
                for k in 0..dof {
                    c1[k] = c1[k].max(d1[k].abs());
                }
            }
        }
        c1
    }
}

/// Second derivatives of the natural cubic spline through `y` at unit spacing (zero at the
/// ends): the tridiagonal system m[i-1] + 4 m[i] + m[i+1] = 6 (y[i+1] - 2 y[i] + y[i-1]).
fn natural_second_derivatives(y: &[f64]) -> Vec<f64> {
    let n = y.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let inner = n - 2;
    let mut diag = vec![4.0; inner];
    let mut rhs: Vec<f64> = (1..n - 1)
        .map(|i| 6.0 * (y[i + 1] - 2.0 * y[i] + y[i - 1]))
        .collect();
    for i in 1..inner {
        let w = 1.0 / diag[i - 1];
        diag[i] -= w;
        rhs[i] -= w * rhs[i - 1];
    }
    m[inner] = rhs[inner - 1] / diag[inner - 1];
    for i in (0..inner - 1).rev() {
        m[i + 1] = (rhs[i] - m[i + 2]) / diag[i];
    }
    m
}

/// Limits on the path parameter for one profile.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PathLimits {
    v: f64,
    a: f64,
    j: f64,
}

/// A rest-to-rest profile from 0 to the path's length and the stretch that keeps it within
/// the joints' limits.
struct Profile {
    shape: Shape,
    /// Time stretch, 1 or more.
    stretch: f64,
}

/// How s(t) is given.
enum Shape {
    /// One jerk-limited profile (Ruckig) with constant limits on s.
    Ruckig(Trajectory<1>),
    /// A speed that varies along the path (slower where the joints must turn fast), sampled
    /// every `h` seconds: s and its first three derivatives.
    Table { h: f64, samples: Vec<[f64; 4]> },
}

impl Shape {
    fn duration(&self) -> f64 {
        match self {
            Shape::Ruckig(t) => t.get_duration(),
            Shape::Table { h, samples } => h * (samples.len().saturating_sub(1)) as f64,
        }
    }

    fn at(&self, t: f64) -> [f64; 4] {
        match self {
            Shape::Ruckig(traj) => {
                let mut p = DataArrayOrVec::<f64, 1>::new(None, 0.0);
                let mut v = DataArrayOrVec::<f64, 1>::new(None, 0.0);
                let mut a = DataArrayOrVec::<f64, 1>::new(None, 0.0);
                let mut j = DataArrayOrVec::<f64, 1>::new(None, 0.0);
                traj.at_time(
                    t,
                    &mut Some(&mut p),
                    &mut Some(&mut v),
                    &mut Some(&mut a),
                    &mut Some(&mut j),
                    &mut None,
                );
                [p[0], v[0], a[0], j[0]]
            }
            Shape::Table { h, samples } => {
                let x = (t / h).clamp(0.0, (samples.len() - 1) as f64);
                let i = (x.floor() as usize).min(samples.len().saturating_sub(2));
                let f = x - i as f64;
                let (a, b) = (samples[i], samples[(i + 1).min(samples.len() - 1)]);
                [0, 1, 2, 3].map(|k| a[k] + (b[k] - a[k]) * f)
            }
        }
    }
}

impl Profile {
    fn duration(&self) -> f64 {
        self.shape.duration() * self.stretch
    }

    /// s and its first three derivatives at stretched time `t`.
    fn at(&self, t: f64) -> [f64; 4] {
        let k = self.stretch;
        let [p, v, a, j] = self.shape.at(t / k);
        [p, v / k, a / (k * k), j / (k * k * k)]
    }
}

fn ruckig_profile(length: f64, l: PathLimits, dt: f64) -> Result<Trajectory<1>, KinematicsError> {
    let err = |reason: String| KinematicsError::Timing { reason };
    let mut otg = Ruckig::<1, ThrowErrorHandler>::new(None, dt);
    let mut input = InputParameter::<1>::new(None);
    input.current_position = DataArrayOrVec::Stack([0.0]);
    input.target_position = DataArrayOrVec::Stack([length]);
    input.max_velocity = DataArrayOrVec::Stack([l.v]);
    input.max_acceleration = DataArrayOrVec::Stack([l.a]);
    input.max_jerk = DataArrayOrVec::Stack([l.j]);
    let mut traj = Trajectory::<1>::new(None);
    let result = otg
        .calculate(&input, &mut traj)
        .map_err(|e| err(e.to_string()))?;
    if !matches!(result, RuckigResult::Working | RuckigResult::Finished) {
        return Err(err(format!("Ruckig returned {result:?} along the path")));
    }
    let duration = traj.get_duration();
    if !duration.is_finite() || duration < 0.0 {
        return Err(err(format!(
            "Ruckig gave duration {duration} along the path"
        )));
    }
    Ok(traj)
}

/// The stretch that brings the joints' velocity, acceleration and jerk along `probe`
/// (unstretched) within `limits` at every sample `dt` apart: max(1, rv, ra^(1/2), rj^(1/3))
/// of the worst ratios to the limits.
fn needed_stretch(spline: &Spline, probe: &Shape, limits: [&[f64]; 3], dt: f64) -> f64 {
    sample_stretches(spline, probe, limits, dt)
        .into_iter()
        .fold(1.0, |m, (_, r)| m.max(r))
}

/// At each sample `dt` apart along `probe`: where it is (s) and the stretch that sample alone
/// would need (max of rv, ra^(1/2), rj^(1/3) over the joints).
fn sample_stretches(
    spline: &Spline,
    probe: &Shape,
    limits: [&[f64]; 3],
    dt: f64,
) -> Vec<(f64, f64)> {
    let [v, a, j] = limits;
    let end = probe.duration();
    let steps = (end / dt).ceil() as usize;
    (0..=steps)
        .map(|i| {
            let [s, sd, sdd, sddd] = probe.at((i as f64 * dt).min(end));
            let (_, d1, d2, d3) = spline.eval3(s);
            let mut r = 0.0f64;
            for k in 0..d1.len() {
                let rv = (d1[k] * sd).abs() / v[k];
                let ra = (d1[k] * sdd + d2[k] * sd * sd).abs() / a[k];
                let jerk = d1[k] * sddd + 3.0 * d2[k] * sd * sdd + d3[k] * sd.powi(3);
                let rj = jerk.abs() / j[k];
                r = r.max(rv).max(ra.sqrt()).max(rj.cbrt());
            }
            (s, r)
        })
        .collect()
}

/// The shortest stretched profile with constant limits on s (Ruckig) over a grid of
/// fractions of the straight-path limits, or `None` when no joint moves along the path.
fn best_constant(
    spline: &Spline,
    limits: [&[f64]; 3],
    dt: f64,
) -> Result<Option<Profile>, KinematicsError> {
    let c1 = spline.slopes();
    let over = |lim: &[f64]| {
        (0..c1.len())
            .filter(|k| c1[*k] > 1e-12)
            .map(|k| lim[k] / c1[k])
            .fold(f64::INFINITY, f64::min)
    };
    let [v, a, j] = limits;
    let base = PathLimits {
        v: over(v),
        a: over(a),
        j: over(j),
    };
    if !base.v.is_finite() {
        return Ok(None);
    }
    let mut best: Option<Profile> = None;
    for fv in GRID {
        for fa in GRID {
            for fj in GRID {
                let l = PathLimits {
                    v: base.v * fv,
                    a: base.a * fa,
                    j: base.j * fj,
                };
                let shape = Shape::Ruckig(ruckig_profile(spline.length(), l, dt)?);
                let stretch = needed_stretch(spline, &shape, limits, CHECK_DT);
                let p = Profile { shape, stretch };
                if best.as_ref().is_none_or(|b| p.duration() < b.duration()) {
                    best = Some(p);
                }
            }
        }
    }
    Ok(best)
}

/// The shortest stretched profile: [`best_constant`], or one whose speed varies along the
/// path ([`varying_profile`]) where that is sooner; `None` when no joint moves along the path.
fn best_profile(
    spline: &Spline,
    limits: [&[f64]; 3],
    dt: f64,
) -> Result<Option<Profile>, KinematicsError> {
    let mut best = best_constant(spline, limits, dt)?;
    // A speed that varies along the path: better where the path is hard only in places (the
    // rounded corners of a carry). Where one speed fits the whole path (a straight leg: the
    // best profile needs no stretch), it would not be.
    let curved = best.as_ref().is_some_and(|b| b.stretch > VARYING_WHEN);
    for share in VARYING_SHARE.into_iter().filter(|_| curved) {
        for tau in VARYING_SMOOTHING {
            // Where a sample needs stretching, the speed limit there is lowered by it (and
            // about a smoothing width around) and the profile made again.
            let mut cap = vec![1.0; VARYING_GRID + 1];
            for _ in 0..VARYING_ROUNDS {
                let Some(shape) = varying_profile(spline, limits, share, tau, &cap) else {
                    break;
                };
                let samples = sample_stretches(spline, &shape, limits, CHECK_DT);
                let stretch = samples.iter().fold(1.0f64, |m, (_, r)| m.max(*r));
                let p = Profile { shape, stretch };
                if best.as_ref().is_none_or(|b| p.duration() < b.duration()) {
                    best = Some(p);
                }
                if stretch <= 1.0 + 1e-9 {
                    break;
                }
                lower_caps(&mut cap, &samples, spline.length());
            }
        }
    }
    Ok(best)
}

/// Shares of the joints' velocity and acceleration limits a varying profile is planned to.
const VARYING_SHARE: [f64; 2] = [0.9, 0.7];
/// Widths of the moving average that smooths a varying profile's speed (s): it turns its
/// jumps in acceleration into ramps, bounding the jerk.
const VARYING_SMOOTHING: [f64; 3] = [0.2, 0.3, 0.45];
/// The stretch of the best constant-limit profile above which a varying one is tried.
const VARYING_WHEN: f64 = 1.05;
/// How many times a varying profile is made again with lower speed limits where it broke one.
const VARYING_ROUNDS: usize = 6;
/// How far around a sample that broke a limit its speed limit is lowered (path parameter).
const VARYING_SPREAD: f64 = 2.0;

/// Lower the speed-limit factors (on x = s'^2) around each sample that needs a stretch r > 1
/// by 1 / r^2, a little more than it needs.
fn lower_caps(cap: &mut [f64], samples: &[(f64, f64)], length: f64) {
    let n = cap.len() - 1;
    let ds = length / n as f64;
    let spread = (VARYING_SPREAD / ds).ceil() as usize;
    for (s, r) in samples {
        if *r <= 1.0 {
            continue;
        }
        let f = 1.0 / (r * r * 1.05);
        let i = ((s / ds).round() as usize).min(n);
        for c in &mut cap[i.saturating_sub(spread)..=(i + spread).min(n)] {
            *c = c.min(f);
        }
    }
}

/// Grid points along the path for a varying profile.
const VARYING_GRID: usize = 2000;
/// Sampling of a varying profile (s).
const VARYING_DT: f64 = 0.001;

/// The fastest speed along the path that keeps every joint within `share` of its velocity and
/// acceleration limits, curvature included (numerical integration of time-optimal path
/// parameterisation: forward at the largest acceleration the joints allow, backward at the
/// largest deceleration, under the speed limit of each point; Bobrow 1985, Pham 2014), then
/// its speed smoothed by a moving average `tau` wide (the jerk is checked after, by the
/// stretch). None for a path along which no joint moves.
fn varying_profile(
    spline: &Spline,
    limits: [&[f64]; 3],
    share: f64,
    tau: f64,
    cap: &[f64],
) -> Option<Shape> {
    let [v, a, jl] = limits;
    let length = spline.length();
    let n = VARYING_GRID;
    let ds = length / n as f64;
    let derivs: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = (0..=n)
        .map(|i| {
            let (_, d1, d2, d3) = spline.eval3(i as f64 * ds);
            (d1, d2, d3)
        })
        .collect();
    // The speed limit x = s'^2 of each point: velocity, and the curvature terms of
    // acceleration (q'' s'^2) and jerk (q''' s'^3) alone within `share` of their limits.
    let x_max: Vec<f64> = derivs
        .iter()
        .map(|(d1, d2, d3)| {
            (0..d1.len())
                .map(|k| {
                    let by_v = if d1[k].abs() > 1e-12 {
                        (share * v[k] / d1[k].abs()).powi(2)
                    } else {
                        f64::INFINITY
                    };
                    let by_a = if d2[k].abs() > 1e-12 {
                        share * a[k] / d2[k].abs()
                    } else {
                        f64::INFINITY
                    };
                    let by_j = if d3[k].abs() > 1e-12 {
                        (share * jl[k] / d3[k].abs()).powf(2.0 / 3.0)
                    } else {
                        f64::INFINITY
                    };
                    by_v.min(by_a).min(by_j)
                })
                .fold(f64::INFINITY, f64::min)
        })
        .zip(cap)
        .map(|(x, c)| x * c)
        .collect();
    if !x_max.iter().any(|x| x.is_finite()) {
        return None;
    }
    // The range of s'' at (s, x): every joint's q' s'' + q'' x within share of its limit.
    let range = |i: usize, x: f64| {
        let (d1, d2, _) = &derivs[i];
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..d1.len() {
            if d1[k].abs() < 1e-9 {
                continue;
            }
            let lim = share * a[k];
            let (p, q) = ((-lim - d2[k] * x) / d1[k], (lim - d2[k] * x) / d1[k]);
            lo = lo.max(p.min(q));
            hi = hi.min(p.max(q));
            // The jerk's 3 q'' s' s'' term within its share too.
            let turning = 3.0 * d2[k].abs() * x.sqrt();
            if turning > 1e-12 {
                let most = share * jl[k] / turning;
                lo = lo.max(-most);
                hi = hi.min(most);
            }
        }
        (lo, hi)
    };
    let mut x = vec![0.0; n + 1];
    for i in 0..n {
        let (_, hi) = range(i, x[i]);
        x[i + 1] = (x[i] + 2.0 * hi.max(0.0) * ds).min(x_max[i + 1]).max(0.0);
    }
    x[n] = 0.0;
    for i in (1..=n).rev() {
        let (lo, _) = range(i, x[i]);
        let back = x[i] + 2.0 * (-lo).max(0.0) * ds;
        x[i - 1] = x[i - 1].min(back);
    }
    x[0] = 0.0;
    // Time at each grid point, then the speed on a uniform clock.
    let speed: Vec<f64> = x.iter().map(|x| x.max(0.0).sqrt()).collect();
    let mut t = vec![0.0; n + 1];
    for i in 0..n {
        let mean = 0.5 * (speed[i] + speed[i + 1]);
        if mean < 1e-12 {
            return None;
        }
        t[i + 1] = t[i] + ds / mean;
    }
    let total = t[n];
    let h = VARYING_DT;
    let steps = (total / h).ceil() as usize;
    let mut sd = Vec::with_capacity(steps + 1);
    let mut j = 0;
    for k in 0..=steps {
        let tk = (k as f64 * h).min(total);
        while j + 1 < n && t[j + 1] < tk {
            j += 1;
        }
        let f = ((tk - t[j]) / (t[j + 1] - t[j]).max(1e-12)).clamp(0.0, 1.0);
        sd.push(speed[j] + (speed[j + 1] - speed[j]) * f);
    }
    // Moving average: m samples wide; the motion ends tau later, at rest.
    let m = ((tau / h).round() as usize).max(1);
    sd.extend(std::iter::repeat_n(0.0, m));
    let mut smooth = Vec::with_capacity(sd.len());
    let mut acc = 0.0;
    for k in 0..sd.len() {
        acc += sd[k];
        if k >= m {
            acc -= sd[k - m];
        }
        smooth.push(acc / m as f64);
    }
    // Integrate, scaled so that the motion ends exactly at the path's end.
    let mut s = vec![0.0; smooth.len()];
    for k in 1..smooth.len() {
        s[k] = s[k - 1] + 0.5 * (smooth[k] + smooth[k - 1]) * h;
    }
    let scale = length / s[s.len() - 1].max(1e-12);
    let diff = |y: &[f64]| -> Vec<f64> {
        (0..y.len())
            .map(|k| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(y.len() - 1));
                (y[b] - y[a]) / ((b - a).max(1) as f64 * h)
            })
            .collect()
    };
    let sd: Vec<f64> = smooth.iter().map(|v| v * scale).collect();
    let sdd = diff(&sd);
    let sddd = diff(&sdd);
    let samples = (0..s.len())
        .map(|k| [s[k] * scale, sd[k], sdd[k], sddd[k]])
        .collect();
    Some(Shape::Table { h, samples })
}

/// Times the motion along `path` (joint configurations, equally spaced along a Cartesian line;
/// the first is the start) from rest to rest, staying on the spline through every point, and
/// samples it at `config.sample_rate_hz`. The last sample is exactly the last point.
pub fn time_along_path(
    arm: &ArmKinematics,
    path: &[Vec<f64>],
    config: &TimingConfig,
) -> Result<JointTrajectory, KinematicsError> {
    let n = arm.dof();
    if path.len() < 2 {
        return crate::timing::time_path(arm, path, config);
    }
    for p in path {
        arm.check_len(p)?;
    }
    let spline = Spline::through(path);
    let v = config.velocities(arm);
    let (a, j) = (config.accelerations(n), config.jerks(n));
    let dt = 1.0 / config.sample_rate_hz;
    let Some(profile) = best_profile(&spline, [&v, &a, &j], dt)? else {
        // A path along which no joint moves: nothing to time.
        return crate::timing::time_path(arm, &path[..1], config);
    };
    let duration = profile.duration();
    let steps = (duration / dt).floor() as usize;
    let mut times: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
    if duration - steps as f64 * dt > 1e-6 {
        times.push(duration);
    }
    let points = times
        .into_iter()
        .map(|t| {
            let [s, sd, sdd, _] = profile.at(t);
            let (q, d1, d2, _) = spline.eval3(s);
            TrajectoryPoint {
                time_from_start: Duration::from_secs_f64(t),
                positions: q,
                velocities: d1.iter().map(|d| d * sd).collect(),
                accelerations: d1
                    .iter()
                    .zip(&d2)
                    .map(|(d, dd)| d * sdd + dd * sd * sd)
                    .collect(),
            }
        })
        .collect::<Vec<_>>();
    let mut traj = JointTrajectory {
        joint_names: arm.joint_names().to_vec(),
        points,
    };
    if let (Some(last), Some(end)) = (traj.points.last_mut(), path.last()) {
        last.positions.clone_from(end);
        last.velocities.fill(0.0);
        last.accelerations.fill(0.0);
    }
    let limits: Vec<&teamtree_hal::JointLimit> = arm.limits().iter().collect();
    teamtree_hal::limits::check_positions(
        &limits,
        traj.points.iter().map(|p| p.positions.as_slice()),
    )
    .map_err(KinematicsError::Limits)?;
    Ok(traj)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::timing::rest_to_rest_min_time;
    use teamtree_urdf::baxter;

    fn left() -> ArmKinematics {
        ArmKinematics::from_model(&baxter(), "left_gripper").unwrap()
    }

    #[test]
    fn the_spline_passes_through_every_point_and_is_c2() {
        let pts: Vec<Vec<f64>> = (0..6)
            .map(|i| vec![(i as f64 * 0.7).sin(), i as f64 * 0.1])
            .collect();
        let s = Spline::through(&pts);
        for (i, p) in pts.iter().enumerate() {
            let (q, _, _) = s.eval(i as f64);
            for k in 0..2 {
                assert!((q[k] - p[k]).abs() < 1e-12, "point {i} joint {k}");
            }
        }
        // Continuous first and second derivative across an inner knot.
        let (_, d1a, d2a) = s.eval(2.0 - 1e-9);
        let (_, d1b, d2b) = s.eval(2.0 + 1e-9);
        assert!((d1a[0] - d1b[0]).abs() < 1e-6 && (d2a[0] - d2b[0]).abs() < 1e-6);
        // A straight line in joint space stays one: no curvature.
        let line: Vec<Vec<f64>> = (0..5).map(|i| vec![i as f64 * 0.2]).collect();
        let spline = Spline::through(&line);
        assert!((spline.slopes()[0] - 0.2).abs() < 1e-12);
        for s in [0.3, 1.5, 3.9] {
            let (_, _, d2, d3) = spline.eval3(s);
            assert!(d2[0].abs() < 1e-12 && d3[0].abs() < 1e-12);
        }
    }

    #[test]
    fn a_straight_joint_path_takes_the_rest_to_rest_optimum_and_keeps_every_limit() {
        let arm = left();
        let cfg = TimingConfig::default();
        let start = vec![-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5];
        let mut end = start.clone();
        end[1] += 0.6;
        end[3] -= 0.3;
        let path: Vec<Vec<f64>> = (0..=10)
            .map(|i| {
                start
                    .iter()
                    .zip(&end)
                    .map(|(a, b)| a + (b - a) * i as f64 / 10.0)
                    .collect()
            })
            .collect();
        let traj = time_along_path(&arm, &path, &cfg).unwrap();
        crate::timing::check_trajectory(&arm, &traj, &cfg).unwrap();
        // Joint 1 (0.6 rad) is the slowest: the profile is its own rest-to-rest optimum, up to
        // the grid over the path limits.
        let v = cfg.velocities(&arm)[1];
        let optimum = rest_to_rest_min_time(0.6, v, cfg.acceleration, cfg.jerk);
        let d = traj.duration().as_secs_f64();
        assert!(
            d >= optimum - 0.011 && d <= optimum * 1.05 + 0.01,
            "{d} vs {optimum}"
        );
        assert_eq!(traj.points.last().unwrap().positions, end);
        assert_eq!(traj.points[0].positions, start);
        // Every sample lies on the line between start and end (a straight path stays straight).
        for p in &traj.points {
            let f = (p.positions[1] - start[1]) / 0.6;
            assert!((p.positions[3] - (start[3] - 0.3 * f)).abs() < 1e-9);
            for k in [0, 2, 4, 5, 6] {
                assert!((p.positions[k] - start[k]).abs() < 1e-12);
            }
        }
    }

    /// `path` timed along its spline keeps every limit: the trajectory check, each sample's
    /// acceleration, and the jerk between full-length samples (the last step is shorter than
    /// dt and ends at rest exactly).
    fn assert_timed_within_limits(arm: &ArmKinematics, path: &[Vec<f64>], cfg: &TimingConfig) {
        let traj = time_along_path(arm, path, cfg).unwrap();
        crate::timing::check_trajectory(arm, &traj, cfg).unwrap();
        let dt = 1.0 / cfg.sample_rate_hz;
        for w in traj.points.windows(2) {
            for k in 0..7 {
                assert!(w[0].accelerations[k].abs() <= cfg.acceleration * (1.0 + 1e-6) + 1e-9);
                let jerk = (w[1].accelerations[k] - w[0].accelerations[k]) / dt;
                if (w[1].time_from_start - w[0].time_from_start).as_secs_f64() > dt * 0.99 {
                    assert!(jerk.abs() <= cfg.jerk * 1.05, "joint {k} jerk {jerk}");
                }
            }
        }
    }

    #[test]
    fn a_path_hard_only_in_one_place_is_sooner_with_a_speed_that_varies_along_it() {
        let arm = left();
        let cfg = TimingConfig::default();
        let start = [-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5];
        // Joint 0 sweeps evenly; joint 1 turns sharply once, in the middle.
        let path: Vec<Vec<f64>> = (0..=60)
            .map(|i| {
                let u = i as f64 / 60.0;
                let mut q = start.to_vec();
                q[0] += 0.8 * u;
                q[1] += 0.15 * (-((u - 0.5) / 0.04).powi(2)).exp();
                q
            })
            .collect();
        let spline = Spline::through(&path);
        let v = cfg.velocities(&arm);
        let (a, j) = (cfg.accelerations(7), cfg.jerks(7));
        let limits = [v.as_slice(), a.as_slice(), j.as_slice()];
        let dt = 1.0 / cfg.sample_rate_hz;
        let constant = best_constant(&spline, limits, dt).unwrap().unwrap();
        let best = best_profile(&spline, limits, dt).unwrap().unwrap();
        assert!(
            matches!(best.shape, Shape::Table { .. }),
            "the varying profile wins"
        );
        println!(
            "FIGURES varying {:.3} s vs constant {:.3} s",
            best.duration(),
            constant.duration()
        );
        assert!(best.duration() < 0.95 * constant.duration());
        assert_timed_within_limits(&arm, &path, &cfg);
    }

    #[test]
    fn accelerations_and_jerk_stay_within_the_limits_on_a_curved_path() {
        let arm = left();
        let cfg = TimingConfig::default();
        let start = [-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5];
        let path: Vec<Vec<f64>> = (0..=20)
            .map(|i| {
                let u = i as f64 / 20.0;
                let mut q = start.to_vec();
                q[0] += 0.5 * (u * 3.0).sin();
                q[1] += 0.4 * u;
                q[5] -= 0.3 * u * u;
                q
            })
            .collect();
        assert_timed_within_limits(&arm, &path, &cfg);
    }
}
