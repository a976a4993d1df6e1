//! Inverse kinematics: Levenberg-Marquardt on the 6-D pose error with joint limits enforced by
//! projection, adaptive damping, stagnation detection and random restarts within the limits,
//! plus an optional null-space pass that optimises a posture preference (e.g. "elbow up")
//! without moving the tip.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Vector3};
use teamtree_hal::Rng;

use crate::arm::{ArmKinematics, Frames};

/// Settings of one IK solve.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    /// Largest allowed absolute value of each component of the pose error (metres for the
    /// position, radians for the rotation vector), as in TRAC-IK.
    pub tolerance: f64,
    /// Give up after this long (restarts included).
    pub timeout: Duration,
    /// Seed of the random restarts; the same seed gives the same answer.
    pub seed: u64,
    /// Keep every joint within its URDF limits (false: only for diagnosing failures).
    pub respect_limits: bool,
    /// Most iterations of one attempt before a restart.
    pub max_iterations_per_attempt: usize,
    /// Most restarts (random seeds) after the first attempt from the given seed.
    pub max_restarts: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            tolerance: 1e-5,
            timeout: Duration::from_millis(5),
            seed: 0x5eed,
            respect_limits: true,
            max_iterations_per_attempt: 50,
            max_restarts: usize::MAX,
        }
    }
}

/// A secondary objective optimised in the null space of the tip task after a solution is found.
#[derive(Debug, Clone, PartialEq)]
pub struct PosturePreference {
    /// Raise the origin of this joint (index in the chain) in the base frame's +z: for Baxter,
    /// joint 3 (`e1`) is the elbow, so this keeps the elbow up.
    pub raise_joint: Option<usize>,
    /// Weight of the height term (per metre).
    pub raise_weight: f64,
    /// Stay near this configuration (e.g. the current state), weighted by `rest_weight`.
    pub rest: Option<Vec<f64>>,
    pub rest_weight: f64,
    /// Most null-space steps.
    pub iterations: usize,
}

impl PosturePreference {
    /// Baxter's elbow-up preference: raise `e1`'s origin, stay close to `rest` if given.
    pub fn baxter_elbow_up(rest: Option<Vec<f64>>) -> PosturePreference {
        PosturePreference {
            raise_joint: Some(3),
            raise_weight: 1.0,
            rest,
            rest_weight: 0.05,
            iterations: 60,
        }
    }
}

/// A configuration that reaches the target within tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    pub q: Vec<f64>,
    /// Norm of the position error (m).
    pub position_error: f64,
    /// Norm of the rotation error (rad).
    pub rotation_error: f64,
    pub iterations: usize,
    pub restarts: usize,
}

/// The closest configuration found when no solution was.
#[derive(Debug, Clone, PartialEq)]
pub struct IkFailure {
    pub best_q: Vec<f64>,
    pub position_error: f64,
    pub rotation_error: f64,
    pub iterations: usize,
    pub restarts: usize,
    pub elapsed: Duration,
}

#[inline]
fn pose_error(target: &Isometry3<f64>, current: &Isometry3<f64>) -> [f64; 6] {
    let dp = target.translation.vector - current.translation.vector;
    let dr: Vector3<f64> = (target.rotation * current.rotation.inverse()).scaled_axis();
    [dp.x, dp.y, dp.z, dr.x, dr.y, dr.z]
}

#[inline]
fn norm2(e: &[f64; 6]) -> f64 {
    e.iter().map(|v| v * v).sum()
}

#[inline]
fn max_abs(e: &[f64; 6]) -> f64 {
    e.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn split_norms(e: &[f64; 6]) -> (f64, f64) {
    (
        (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt(),
        (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt(),
    )
}

/// Solves `a x = b` in place for a symmetric positive definite n x n `a` (row-major); false if
/// `a` is not positive definite.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    true
}

/// Reusable buffers of one solve.
struct Work {
    frames: Frames,
    jac: Vec<f64>,
    a: Vec<f64>,
    g: Vec<f64>,
    trial: Vec<f64>,
}

impl Work {
    fn new(n: usize) -> Work {
        Work {
            frames: Frames::new(n),
            jac: vec![0.0; 6 * n],
            a: vec![0.0; n * n],
            g: vec![0.0; n],
            trial: vec![0.0; n],
        }
    }
}

impl ArmKinematics {
    #[inline]
    fn clamp_joint(&self, i: usize, v: f64, respect: bool) -> f64 {
        if respect {
            v.clamp(self.segs[i].lower, self.segs[i].upper)
        } else {
            v
        }
    }

    /// A configuration drawn uniformly within the limits (continuous joints: within +-pi).
    pub fn random_configuration(&self, rng: &mut Rng) -> Vec<f64> {
        self.segs
            .iter()
            .map(|s| {
                let lo = if s.lower.is_finite() {
                    s.lower
                } else {
                    -std::f64::consts::PI
                };
                let hi = if s.upper.is_finite() {
                    s.upper
                } else {
                    std::f64::consts::PI
                };
                rng.range_f64(lo, hi)
            })
            .collect()
    }

    /// Given the clamped trial in `w.trial`, solves the LM step for the unclamped joints with
    /// the clamped ones fixed at their limits, and stores the result in `w.trial`.
    fn resolve_with_clamped(&self, q: &[f64], e: &[f64; 6], lambda: f64, w: &mut Work) {
        let n = self.dof();
        let free: Vec<bool> = (0..n).map(|i| w.trial[i] == q[i] + w.g[i]).collect();
        // residual after the clamped joints' moves: e - J_c dq_c
        let mut r = *e;
        for (i, f) in free.iter().enumerate() {
            if !f {
                let d = w.trial[i] - q[i];
                for (k, rk) in r.iter_mut().enumerate() {
                    *rk -= w.jac[6 * i + k] * d;
                }
            }
        }
        for a in 0..n {
            for b in 0..n {
                w.a[a * n + b] = if free[a] && free[b] {
                    (0..6)
                        .map(|k| w.jac[6 * a + k] * w.jac[6 * b + k])
                        .sum::<f64>()
                } else {
                    0.0
                };
            }
            w.a[a * n + a] += if free[a] { lambda } else { 1.0 };
            w.g[a] = if free[a] {
                (0..6).map(|k| w.jac[6 * a + k] * r[k]).sum()
            } else {
                0.0
            };
        }
        if cholesky_solve(&mut w.a, &mut w.g, n) {
            for i in 0..n {
                if free[i] {
                    w.trial[i] = self.clamp_joint(i, q[i] + w.g[i], true);
                }
            }
        }
    }

    #[allow(clippy::needless_range_loop)] // joint-indexed math over several buffers
    /// One LM attempt from `q` (modified in place). Returns the final squared error, the error,
    /// and whether it converged.
    fn lm_attempt(
        &self,
        target: &Isometry3<f64>,
        q: &mut [f64],
        opts: &IkOptions,
        deadline: Instant,
        w: &mut Work,
        iterations: &mut usize,
    ) -> ([f64; 6], bool) {
        let n = self.dof();
        self.frames(q, &mut w.frames);
        let mut e = pose_error(target, &w.frames.tip);
        let mut err2 = norm2(&e);
        if max_abs(&e) < opts.tolerance {
            return (e, true);
        }
        let mut lambda = 1e-3;
        let mut slow = 0;
        let mut jac_fresh = false;
        for it in 0..opts.max_iterations_per_attempt {
            *iterations += 1;
            if it % 4 == 3 && Instant::now() >= deadline {
                break;
            }
            if !jac_fresh {
                self.jacobian_into(&w.frames, &mut w.jac);
                jac_fresh = true;
            }
            // A = J^T J + lambda I, g = J^T e
            for r in 0..n {
                let cr = &w.jac[6 * r..6 * r + 6];
                for c in 0..=r {
                    let cc = &w.jac[6 * c..6 * c + 6];
                    let s = cr[0] * cc[0]
                        + cr[1] * cc[1]
                        + cr[2] * cc[2]
                        + cr[3] * cc[3]
                        + cr[4] * cc[4]
                        + cr[5] * cc[5];
                    w.a[r * n + c] = s;
                    w.a[c * n + r] = s;
                }
                w.a[r * n + r] += lambda;
                w.g[r] = cr.iter().zip(&e).map(|(a, b)| a * b).sum();
            }
            if !cholesky_solve(&mut w.a, &mut w.g, n) {
                lambda *= 10.0;
                continue;
            }
            let mut clamped = false;
            for i in 0..n {
                w.trial[i] = self.clamp_joint(i, q[i] + w.g[i], opts.respect_limits);
                clamped |= w.trial[i] != q[i] + w.g[i];
            }
            if clamped {
                // Active set: joints that hit a limit move to it; the others re-solve for the
                // rest of the error, so a solution on the boundary is still found quickly.
                self.resolve_with_clamped(q, &e, lambda, w);
            }
            let tip = self.fk_unchecked(&w.trial);
            let e_new = pose_error(target, &tip);
            let err2_new = norm2(&e_new);
            if err2_new < err2 {
                slow = if err2_new > 0.9 * err2 { slow + 1 } else { 0 };
                q.copy_from_slice(&w.trial);
                e = e_new;
                err2 = err2_new;
                if max_abs(&e) < opts.tolerance {
                    return (e, true);
                }
                lambda = (lambda * 0.2).max(1e-12);
                self.frames(q, &mut w.frames);
                jac_fresh = false;
                if slow > 6 {
                    break;
                }
            } else {
                lambda *= 8.0;
                if lambda > 1e4 {
                    break;
                }
            }
        }
        (e, false)
    }

    /// Solves for a configuration whose tip pose is `target`, starting from `seed` (warm start:
    /// pass the current joint state) and restarting from random configurations within the
    /// limits until `opts.timeout`.
    pub fn ik(
        &self,
        target: &Isometry3<f64>,
        seed: &[f64],
        opts: &IkOptions,
    ) -> Result<IkSolution, IkFailure> {
        let start = Instant::now();
        let deadline = start + opts.timeout;
        let n = self.dof();
        let mut w = Work::new(n);
        let mut rng = Rng::new(opts.seed);
        let mut q: Vec<f64> = if seed.len() == n {
            seed.iter()
                .enumerate()
                .map(|(i, v)| self.clamp_joint(i, *v, opts.respect_limits))
                .collect()
        } else {
            self.mid_limits()
        };
        let mut best: Option<(f64, Vec<f64>, [f64; 6])> = None;
        let mut iterations = 0;
        let mut restarts = 0;
        loop {
            let (e, ok) = self.lm_attempt(target, &mut q, opts, deadline, &mut w, &mut iterations);
            if ok {
                let (position_error, rotation_error) = split_norms(&e);
                return Ok(IkSolution {
                    q,
                    position_error,
                    rotation_error,
                    iterations,
                    restarts,
                });
            }
            let err2 = norm2(&e);
            if best.as_ref().is_none_or(|b| err2 < b.0) {
                best = Some((err2, q.clone(), e));
            }
            if Instant::now() >= deadline || restarts >= opts.max_restarts {
                break;
            }
            restarts += 1;
            q = self.random_configuration(&mut rng);
        }
        let (_, best_q, e) = best.unwrap_or_else(|| (f64::INFINITY, q.clone(), [f64::INFINITY; 6]));
        let (position_error, rotation_error) = split_norms(&e);
        Err(IkFailure {
            best_q,
            position_error,
            rotation_error,
            iterations,
            restarts,
            elapsed: start.elapsed(),
        })
    }

    fn preference_value(&self, q: &[f64], f: &Frames, pref: &PosturePreference) -> f64 {
        let mut h = 0.0;
        if let Some(k) = pref.raise_joint.filter(|k| *k < self.dof()) {
            h += pref.raise_weight * f.points[k].z;
        }
        if let Some(rest) = pref.rest.as_ref().filter(|r| r.len() == q.len()) {
            h -= 0.5
                * pref.rest_weight
                * q.iter()
                    .zip(rest)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>();
        }
        h
    }

    #[allow(clippy::needless_range_loop)]
    fn preference_gradient(
        &self,
        q: &[f64],
        f: &Frames,
        pref: &PosturePreference,
        grad: &mut [f64],
    ) {
        grad.fill(0.0);
        if let Some(k) = pref.raise_joint.filter(|k| *k < self.dof()) {
            let pk = f.points[k];
            for j in 0..k {
                let dz = if self.segs[j].prismatic {
                    f.axes[j].z
                } else {
                    f.axes[j].cross(&(pk - f.points[j])).z
                };
                grad[j] += pref.raise_weight * dz;
            }
        }
        if let Some(rest) = pref.rest.as_ref().filter(|r| r.len() == q.len()) {
            for ((g, a), b) in grad.iter_mut().zip(q).zip(rest) {
                *g -= pref.rest_weight * (a - b);
            }
        }
    }

    /// Like [`ik`](Self::ik), then moves the solution through the arm's null space (the tip
    /// stays on the target) to increase `pref`, e.g. to keep Baxter's elbow up.
    pub fn ik_with_preference(
        &self,
        target: &Isometry3<f64>,
        seed: &[f64],
        opts: &IkOptions,
        pref: &PosturePreference,
    ) -> Result<IkSolution, IkFailure> {
        let mut sol = self.ik(target, seed, opts)?;
        let n = self.dof();
        if n <= 6 {
            return Ok(sol);
        }
        let mut w = Work::new(n);
        let mut grad = vec![0.0; n];
        let mut alpha = 0.2;
        let polish = IkOptions {
            max_restarts: 0,
            max_iterations_per_attempt: 30,
            ..opts.clone()
        };
        self.frames(&sol.q, &mut w.frames);
        let mut h = self.preference_value(&sol.q, &w.frames, pref);
        for _ in 0..pref.iterations {
            self.jacobian_into(&w.frames, &mut w.jac);
            self.preference_gradient(&sol.q, &w.frames, pref, &mut grad);
            // Null-space projection: g - J^T (J J^T + eps I)^-1 J g.
            let mut jjt = [0.0; 36];
            for r in 0..6 {
                for c in 0..6 {
                    jjt[r * 6 + c] = (0..n)
                        .map(|k| w.jac[6 * k + r] * w.jac[6 * k + c])
                        .sum::<f64>();
                }
                jjt[r * 6 + r] += 1e-6;
            }
            let mut jg = [0.0; 6];
            for (r, v) in jg.iter_mut().enumerate() {
                *v = (0..n).map(|k| w.jac[6 * k + r] * grad[k]).sum();
            }
            if !cholesky_solve(&mut jjt, &mut jg, 6) {
                break;
            }
            let mut step: Vec<f64> = (0..n)
                .map(|k| grad[k] - (0..6).map(|r| w.jac[6 * k + r] * jg[r]).sum::<f64>())
                .collect();
            let big = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if big < 1e-6 {
                break;
            }
            let scale = (alpha / big).min(1.0);
            step.iter_mut().for_each(|v| *v *= scale);
            let mut cand: Vec<f64> = (0..n)
                .map(|i| self.clamp_joint(i, sol.q[i] + step[i], true))
                .collect();
            let deadline = Instant::now() + opts.timeout;
            let mut its = 0;
            let (e, ok) = self.lm_attempt(target, &mut cand, &polish, deadline, &mut w, &mut its);
            self.frames(&cand, &mut w.frames);
            let h_new = self.preference_value(&cand, &w.frames, pref);
            if ok && h_new > h + 1e-9 {
                let (pe, re) = split_norms(&e);
                sol = IkSolution {
                    q: cand,
                    position_error: pe,
                    rotation_error: re,
                    iterations: sol.iterations + its,
                    ..sol
                };
                h = h_new;
                alpha = (alpha * 1.5).min(0.3);
            } else {
                alpha *= 0.5;
                self.frames(&sol.q, &mut w.frames);
                if alpha < 1e-3 {
                    break;
                }
            }
        }
        Ok(sol)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use teamtree_urdf::{baxter, six_axis, BAXTER_URDF};

    fn left() -> ArmKinematics {
        ArmKinematics::from_model(&baxter(), "left_gripper").unwrap()
    }

    fn pose_err(arm: &ArmKinematics, q: &[f64], target: &Isometry3<f64>) -> f64 {
        max_abs(&pose_error(target, &arm.fk(q).unwrap()))
    }

    #[test]
    fn fk_matches_the_k_crate_on_both_baxter_arms() {
        let robot = teamtree_urdf::urdf_rs::read_from_string(BAXTER_URDF).unwrap();
        let kchain = k::Chain::<f64>::from(&robot);
        let mut rng = Rng::new(7);
        for side in ["left_gripper", "right_gripper"] {
            let arm = ArmKinematics::from_model(&baxter(), side).unwrap();
            let serial = k::SerialChain::from_end(kchain.find_link(side).unwrap());
            for _ in 0..50 {
                let q = arm.random_configuration(&mut rng);
                serial.set_joint_positions(&q).unwrap();
                let theirs = serial.end_transform();
                let ours = arm.fk(&q).unwrap();
                assert!((theirs.translation.vector - ours.translation.vector).norm() < 1e-9);
                assert!(theirs.rotation.angle_to(&ours.rotation) < 1e-9);
            }
        }
    }

    #[test]
    fn baxter_zero_pose_matches_the_urdf_by_hand() {
        // the URDF writes the arm mount's yaw as 0.7854, not pi/4
        #[allow(clippy::approx_constant)] // it is the URDF's number, not pi/4
        const MOUNT_YAW: f64 = 0.785_4;
        // At q = 0 the left arm's s0 axis is at arm_mount + (0.055695, 0, 0.011038); the tip is
        // 1.0 m+ out along the mount's x axis (rotated +45 degrees about z).
        let arm = left();
        let s0 = arm.joint_frame(&[0.0; 7], 0).unwrap();
        assert!(
            (s0.translation.vector
                - nalgebra::Vector3::new(
                    0.024645 + 0.055695 * MOUNT_YAW.cos(),
                    0.219645 + 0.055695 * MOUNT_YAW.sin(),
                    0.118588 + 0.011038
                ))
            .norm()
                < 1e-6
        );
        let tip = arm.fk(&[0.0; 7]).unwrap().translation.vector;
        let out = tip - s0.translation.vector;
        assert!(
            out.x > 0.5 && out.y > 0.5,
            "left arm at zero points forward-left: {out:?}"
        );
        assert!((out.x - out.y).abs() < 0.01);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for arm in [
            left(),
            ArmKinematics::from_model(&six_axis(), "tool0").unwrap(),
        ] {
            let mut rng = Rng::new(3);
            let q = arm.random_configuration(&mut rng);
            let jac = arm.jacobian(&q).unwrap();
            let t0 = arm.fk(&q).unwrap();
            let h = 1e-7;
            for j in 0..arm.dof() {
                let mut qh = q.clone();
                qh[j] += h;
                let e = pose_error(&arm.fk(&qh).unwrap(), &t0);
                for r in 0..6 {
                    assert!((e[r] / h - jac[(r, j)]).abs() < 1e-5, "joint {j} row {r}");
                }
            }
        }
    }

    #[test]
    fn ik_solves_random_poses_within_limits_and_tolerance() {
        for arm in [
            left(),
            ArmKinematics::from_model(&six_axis(), "tool0").unwrap(),
        ] {
            let mut rng = Rng::new(11);
            let opts = IkOptions {
                timeout: Duration::from_secs(1),
                ..IkOptions::default()
            };
            for _ in 0..100 {
                let target = arm.fk(&arm.random_configuration(&mut rng)).unwrap();
                let sol = arm.ik(&target, &arm.mid_limits(), &opts).unwrap();
                assert!(arm.within_limits(&sol.q, 0.0), "{:?}", sol.q);
                assert!(pose_err(&arm, &sol.q, &target) < 1e-5);
                assert!(sol.position_error < 2e-5 && sol.rotation_error < 2e-5);
            }
        }
    }

    #[test]
    fn warm_start_stays_near_the_seed() {
        let arm = left();
        let q0 = vec![0.3, -0.6, -0.2, 1.4, 0.3, 0.9, -0.2];
        let mut t = arm.fk(&q0).unwrap();
        t.translation.vector.z += 0.01;
        let sol = arm.ik(&t, &q0, &IkOptions::default()).unwrap();
        assert_eq!(sol.restarts, 0);
        let jump = sol
            .q
            .iter()
            .zip(&q0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(jump < 0.1, "jump {jump}");
    }

    #[test]
    fn unreachable_pose_fails_with_the_closest_configuration() {
        let arm = left();
        let mut t = arm.fk(&arm.mid_limits()).unwrap();
        t.translation.vector.x += 3.0;
        let opts = IkOptions {
            timeout: Duration::from_millis(20),
            ..IkOptions::default()
        };
        let f = arm.ik(&t, &arm.mid_limits(), &opts).unwrap_err();
        assert!(f.position_error > 1.5);
        assert!(arm.within_limits(&f.best_q, 0.0));
    }

    #[test]
    fn elbow_up_preference_raises_the_elbow_and_keeps_the_tip() {
        let arm = left();
        let mut rng = Rng::new(5);
        let opts = IkOptions {
            timeout: Duration::from_secs(1),
            ..IkOptions::default()
        };
        let mut raised = 0;
        for _ in 0..40 {
            let target = arm.fk(&arm.random_configuration(&mut rng)).unwrap();
            let seed = arm.random_configuration(&mut rng);
            let plain = arm.ik(&target, &seed, &opts).unwrap();
            let pref = arm
                .ik_with_preference(
                    &target,
                    &seed,
                    &opts,
                    &PosturePreference::baxter_elbow_up(None),
                )
                .unwrap();
            assert!(pose_err(&arm, &pref.q, &target) < 1e-5);
            assert!(arm.within_limits(&pref.q, 0.0));
            let z = |q: &[f64]| arm.joint_frame(q, 3).unwrap().translation.z;
            assert!(z(&pref.q) >= z(&plain.q) - 1e-9);
            if z(&pref.q) > z(&plain.q) + 0.01 {
                raised += 1;
            }
        }
        // Random targets: the plain solution already has its elbow up in about half of them.
        println!("elbow raised in {raised} of 40 cases");
        assert!(raised >= 15, "elbow raised in only {raised} of 40 cases");
    }

    #[test]
    fn wrong_joint_count_is_an_error() {
        assert!(matches!(
            left().fk(&[0.0; 6]),
            Err(crate::KinematicsError::WrongJointCount {
                expected: 7,
                got: 6,
                ..
            })
        ));
    }
}
