//! Calibration of the frame tree from observations:
//!
//! - [`fit_table`]: the table frame from three or more points measured on its surface (a plane
//!   fit by SVD; origin at the first point, x axis toward the second, z up toward the side of
//!   the plane where the measuring frame's origin, the robot base, is).
//! - [`solve_pnp`]: a camera's pose from pixel observations of markers with known 3D positions
//!   and the intrinsics fx fy cx cy (DLT for 6+ non-coplanar points, a homography for 4+
//!   coplanar ones, then Levenberg-Marquardt on the reprojection error).
//! - [`hand_eye`]: the pose of a camera on the arm in the link it is mounted on, from pairs of
//!   arm poses and target poses seen by the camera (AX = XB, Park-Martin).
//!
//! The observation files the CLI reads are [`TableObservations`] and [`CameraObservations`];
//! [`calibrate_table_yaml`] and [`calibrate_camera_yaml`] turn them into a [`Calibration`] that
//! [`Calibration::apply`] writes into a [`FrameTree`].
//!
//! Camera frames follow the OpenCV convention: x right, y down, z along the optical axis.

use std::path::Path;

use nalgebra::{
    DMatrix, Isometry3, Matrix3, Matrix3x4, Matrix6, Point2, Point3, Rotation3, SymmetricEigen,
    Translation3, UnitQuaternion, Vector2, Vector3, Vector6,
};
use serde::{Deserialize, Serialize};

use crate::frames::{FrameTree, PoseEntry};
use crate::KinematicsError;

fn too_few(what: &str, needed: usize, got: usize) -> KinematicsError {
    KinematicsError::TooFewObservations {
        what: what.to_string(),
        needed,
        got,
    }
}

fn degenerate(what: &str, reason: impl Into<String>) -> KinematicsError {
    KinematicsError::Degenerate {
        what: what.to_string(),
        reason: reason.into(),
    }
}

/// Root mean square of `values`.
fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m: f64, v| m.max(v.abs()))
}

/// Centroid, and the principal axes of `points` (columns, by decreasing spread) with their
/// singular values.
fn principal_axes(points: &[Point3<f64>]) -> (Point3<f64>, Matrix3<f64>, Vector3<f64>) {
    let n = points.len().max(1) as f64;
    let centroid = Point3::from(points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n);
    let mut scatter = Matrix3::zeros();
    for p in points {
        let d = p - centroid;
        scatter += d * d.transpose();
    }
    // The scatter matrix is symmetric: its SVD gives the principal axes and the squared
    // singular values of the centred points.
    let svd = scatter.svd(true, false);
    let u = svd.u.unwrap_or_else(Matrix3::identity);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let axes = Matrix3::from_columns(&[u.column(idx[0]), u.column(idx[1]), u.column(idx[2])]);
    let sv = Vector3::new(
        svd.singular_values[idx[0]].max(0.0).sqrt(),
        svd.singular_values[idx[1]].max(0.0).sqrt(),
        svd.singular_values[idx[2]].max(0.0).sqrt(),
    );
    (centroid, axes, sv)
}

/// The unit vector `v` minimising |A v| given `ata` = AᵀA (eigenvector of the smallest
/// eigenvalue).
fn null_vector(ata: DMatrix<f64>) -> nalgebra::DVector<f64> {
    let eig = SymmetricEigen::new(ata);
    let mut best = 0;
    for i in 1..eig.eigenvalues.len() {
        if eig.eigenvalues[i] < eig.eigenvalues[best] {
            best = i;
        }
    }
    eig.eigenvectors.column(best).into_owned()
}

/// The rotation closest to `m` (Frobenius norm).
fn nearest_rotation(m: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Matrix3::identity();
    };
    let d = (u * v_t).determinant().signum();
    u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * v_t
}

fn isometry(r: &Matrix3<f64>, t: Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r)),
    )
}

// ---------------------------------------------------------------------------------------------
// Table

/// The fitted table frame and how well the points lie on it.
#[derive(Debug, Clone)]
pub struct TableFit {
    /// Pose of the table frame in the frame the points were measured in.
    pub pose: Isometry3<f64>,
    /// Signed distance of each point from the fitted plane (metres, + is above).
    pub residuals: Vec<f64>,
    pub rms: f64,
    pub max: f64,
}

/// Fit the table frame to `points` (at least three, not all on one line), given in the frame
/// whose origin is the robot base: z is the plane normal pointing toward the base's side of
/// the plane (straight up, +z of the measuring frame, when the base is within 1 cm of the
/// plane), the origin is the first point projected onto the plane, and x points from it toward
/// the next point at least 1 cm away.
pub fn fit_table(points: &[Point3<f64>]) -> Result<TableFit, KinematicsError> {
    fit_table_anchored(points, None)
}

/// As [`fit_table`], but when `anchor` is given the plane comes from the points and the frame's
/// origin and x axis from the anchor: `(origin, x_toward)`, both projected onto the plane. For
/// points touched on a flat top, which fix its height and tilt but not where on it the frame
/// is: that comes from the marks the points were taken at.
pub fn fit_table_anchored(
    points: &[Point3<f64>],
    anchor: Option<(Point3<f64>, Point3<f64>)>,
) -> Result<TableFit, KinematicsError> {
    const WHAT: &str = "table fit";
    if points.len() < 3 {
        return Err(too_few(WHAT, 3, points.len()));
    }
    if points
        .iter()
        .any(|p| !p.coords.iter().all(|v| v.is_finite()))
    {
        return Err(degenerate(WHAT, "a point is not finite"));
    }
    let (centroid, axes, sv) = principal_axes(points);
    let spread = sv[0] / (points.len() as f64).sqrt();
    if sv[1] < 1e-3 * sv[0].max(1e-12) || spread < 1e-4 {
        return Err(degenerate(
            WHAT,
            "the points lie on one line (or one spot); measure at least three points that span the table",
        ));
    }
    let mut z: Vector3<f64> = axes.column(2).into_owned();
    let base_side = z.dot(&(Point3::origin() - centroid));
    if base_side.abs() > 0.01 {
        if base_side < 0.0 {
            z = -z;
        }
    } else if z.z < 0.0 {
        z = -z;
    }
    let onto_plane = |p: &Point3<f64>| p - z * z.dot(&(p - centroid));
    let (origin, x_dir) = match anchor {
        Some((o, x)) => {
            let origin = onto_plane(&o);
            let d = onto_plane(&x) - origin;
            if d.norm() < 0.01 {
                return Err(degenerate(
                    WHAT,
                    "the anchor's x point is within 1 cm of its origin",
                ));
            }
            (origin, d)
        }
        None => {
            let origin = onto_plane(&points[0]);
            let d = points[1..]
                .iter()
                .map(|p| onto_plane(p) - origin)
                .find(|d| d.norm() > 0.01)
                .ok_or_else(|| degenerate(WHAT, "all points are within 1 cm of the first one"))?;
            (origin, d)
        }
    };
    let x = x_dir.normalize();
    let y = z.cross(&x);
    let r = Matrix3::from_columns(&[x, y, z]);
    let residuals: Vec<f64> = points.iter().map(|p| z.dot(&(p - centroid))).collect();
    Ok(TableFit {
        pose: isometry(&r, origin.coords),
        rms: rms(&residuals),
        max: max_abs(&residuals),
        residuals,
    })
}

// ---------------------------------------------------------------------------------------------
// PnP

/// Pinhole intrinsics in pixels (no distortion: undistort the pixels first).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Intrinsics {
    /// The pixel where the camera-frame point `p` is seen (`None` behind the camera).
    pub fn project(&self, p: &Point3<f64>) -> Option<Point2<f64>> {
        (p.z > 1e-9)
            .then(|| Point2::new(self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    fn normalized(&self, px: &Point2<f64>) -> Vector2<f64> {
        Vector2::new((px.x - self.cx) / self.fx, (px.y - self.cy) / self.fy)
    }

    fn check(&self) -> Result<(), KinematicsError> {
        let ok = [self.fx, self.fy, self.cx, self.cy]
            .iter()
            .all(|v| v.is_finite())
            && self.fx > 0.0
            && self.fy > 0.0;
        if ok {
            Ok(())
        } else {
            Err(KinematicsError::InvalidConfig {
                what: "camera intrinsics".to_string(),
                reason: format!(
                    "fx {} fy {} cx {} cy {}: need finite values and fx, fy > 0",
                    self.fx, self.fy, self.cx, self.cy
                ),
            })
        }
    }
}

/// A camera pose from PnP and its reprojection residuals.
#[derive(Debug, Clone)]
pub struct PnpFit {
    /// Pose of the camera in the frame of the 3D points.
    pub camera_pose: Isometry3<f64>,
    /// Reprojection error per observation, pixels.
    pub residuals_px: Vec<f64>,
    pub rms_px: f64,
    pub max_px: f64,
    /// Levenberg-Marquardt iterations used.
    pub iterations: usize,
    /// Whether the start came from the planar (homography) solution.
    pub planar: bool,
}

/// The pose of `camera_T_world` from the direct linear transform on 6+ non-coplanar points.
fn dlt(points: &[Point3<f64>], normalized: &[Vector2<f64>]) -> Option<Isometry3<f64>> {
    // Condition: centre the points and scale them to unit RMS distance.
    let n = points.len() as f64;
    let c = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let s = (points
        .iter()
        .map(|p| (p.coords - c).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    if s < 1e-12 {
        return None;
    }
    let mut a = DMatrix::<f64>::zeros(2 * points.len(), 12);
    for (i, (p, x)) in points.iter().zip(normalized).enumerate() {
        let q = (p.coords - c) / s;
        let h = [q.x, q.y, q.z, 1.0];
        for k in 0..4 {
            a[(2 * i, k)] = h[k];
            a[(2 * i, 8 + k)] = -x.x * h[k];
            a[(2 * i + 1, 4 + k)] = h[k];
            a[(2 * i + 1, 8 + k)] = -x.y * h[k];
        }
    }
    let v = null_vector(a.transpose() * &a);
    let mut p = Matrix3x4::from_row_slice(v.as_slice());
    // Undo the conditioning: P_world = P_cond * [I/s, -c/s; 0 1].
    let m: Matrix3<f64> = p.fixed_columns::<3>(0).into_owned();
    let t = p.column(3) - m * c / s;
    let m = m / s;
    p.fixed_columns_mut::<3>(0).copy_from(&m);
    p.set_column(3, &t);
    let mut m: Matrix3<f64> = p.fixed_columns::<3>(0).into_owned();
    let mut t: Vector3<f64> = p.column(3).into_owned();
    if m.determinant() < 0.0 {
        m = -m;
        t = -t;
    }
    let svd = m.svd(false, false);
    let scale = svd.singular_values.mean();
    if scale < 1e-12 {
        return None;
    }
    Some(isometry(&nearest_rotation(&m), t / scale))
}

/// The pose of `camera_T_world` from a homography on 4+ points on one plane.
fn planar_pose(
    points: &[Point3<f64>],
    normalized: &[Vector2<f64>],
    centroid: Point3<f64>,
    axes: &Matrix3<f64>,
) -> Option<Isometry3<f64>> {
    let e1: Vector3<f64> = axes.column(0).into_owned();
    let e2: Vector3<f64> = axes.column(1).into_owned();
    let e3 = e1.cross(&e2);
    let world_t_plane = isometry(&Matrix3::from_columns(&[e1, e2, e3]), centroid.coords);
    let plane: Vec<Vector2<f64>> = points
        .iter()
        .map(|p| {
            let d = p - centroid;
            Vector2::new(e1.dot(&d), e2.dot(&d))
        })
        .collect();
    let n = plane.len() as f64;
    let s = (plane.iter().map(|q| q.norm_squared()).sum::<f64>() / n).sqrt();
    if s < 1e-12 {
        return None;
    }
    let mut a = DMatrix::<f64>::zeros(2 * points.len(), 9);
    for (i, (q, x)) in plane.iter().zip(normalized).enumerate() {
        let h = [q.x / s, q.y / s, 1.0];
        for k in 0..3 {
            a[(2 * i, k)] = h[k];
            a[(2 * i, 6 + k)] = -x.x * h[k];
            a[(2 * i + 1, 3 + k)] = h[k];
            a[(2 * i + 1, 6 + k)] = -x.y * h[k];
        }
    }
    let v = null_vector(a.transpose() * &a);
    let h = Matrix3::from_row_slice(v.as_slice());
    let mut h1: Vector3<f64> = h.column(0) / s;
    let mut h2: Vector3<f64> = h.column(1) / s;
    let mut h3: Vector3<f64> = h.column(2).into_owned();
    let lambda = (h1.norm() + h2.norm()) / 2.0;
    if lambda < 1e-12 {
        return None;
    }
    if h3.z < 0.0 {
        h1 = -h1;
        h2 = -h2;
        h3 = -h3;
    }
    let r1 = h1 / lambda;
    let r2 = h2 / lambda;
    let r = nearest_rotation(&Matrix3::from_columns(&[r1, r2, r1.cross(&r2)]));
    let camera_t_plane = isometry(&r, h3 / lambda);
    Some(camera_t_plane * world_t_plane.inverse())
}

/// Reprojection residuals (pixels, u then v per point) of `camera_t_world`; `None` when a
/// point is behind the camera.
fn reprojection(
    camera_t_world: &Isometry3<f64>,
    points: &[Point3<f64>],
    pixels: &[Point2<f64>],
    k: &Intrinsics,
) -> Option<Vec<Vector2<f64>>> {
    points
        .iter()
        .zip(pixels)
        .map(|(p, px)| k.project(&(camera_t_world * p)).map(|q| q - px))
        .collect()
}

/// Levenberg-Marquardt on the reprojection error, over `camera_T_world`.
fn refine_pnp(
    start: Isometry3<f64>,
    points: &[Point3<f64>],
    pixels: &[Point2<f64>],
    k: &Intrinsics,
) -> (Isometry3<f64>, usize) {
    let cost = |t: &Isometry3<f64>| {
        reprojection(t, points, pixels, k)
            .map(|r| r.iter().map(|e| e.norm_squared()).sum::<f64>())
            .unwrap_or(f64::INFINITY)
    };
    let mut pose = start;
    let mut current = cost(&pose);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for _ in 0..100 {
        iterations += 1;
        let mut jtj = Matrix6::<f64>::zeros();
        let mut jtr = Vector6::<f64>::zeros();
        for (p, px) in points.iter().zip(pixels) {
            let c = pose * p;
            if c.z <= 1e-9 {
                continue;
            }
            let iz = 1.0 / c.z;
            let e = Vector2::new(k.fx * c.x * iz + k.cx - px.x, k.fy * c.y * iz + k.cy - px.y);
            // d(pixel)/d(camera point)
            let dp = nalgebra::Matrix2x3::new(
                k.fx * iz,
                0.0,
                -k.fx * c.x * iz * iz,
                0.0,
                k.fy * iz,
                -k.fy * c.y * iz * iz,
            );
            // Perturbation pose <- exp([w, v]) pose: d(point)/d(w) = -[c]x, d(point)/d(v) = I.
            let dw = -c.coords.cross_matrix();
            let mut j = nalgebra::Matrix2x6::<f64>::zeros();
            j.fixed_columns_mut::<3>(0).copy_from(&(dp * dw));
            j.fixed_columns_mut::<3>(3).copy_from(&dp);
            jtj += j.transpose() * j;
            jtr += j.transpose() * e;
        }
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj;
            for i in 0..6 {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-9);
            }
            let Some(delta) = a.cholesky().map(|ch| ch.solve(&(-jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let w = Vector3::new(delta[0], delta[1], delta[2]);
            let v = Vector3::new(delta[3], delta[4], delta[5]);
            let step =
                Isometry3::from_parts(Translation3::from(v), UnitQuaternion::from_scaled_axis(w));
            let candidate = step * pose;
            let c = cost(&candidate);
            if c < current {
                let done = current - c < 1e-14 * current.max(1e-30) || delta.norm() < 1e-12;
                pose = candidate;
                current = c;
                lambda = (lambda / 10.0).max(1e-12);
                improved = !done;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (pose, iterations)
}

/// The pose of a camera in the frame of `points` from their pixels `pixels` (same order) and
/// the intrinsics: 4 or more points on one plane, or 6 or more not on one plane.
pub fn solve_pnp(
    points: &[Point3<f64>],
    pixels: &[Point2<f64>],
    k: &Intrinsics,
) -> Result<PnpFit, KinematicsError> {
    const WHAT: &str = "camera pose (PnP)";
    k.check()?;
    if points.len() != pixels.len() {
        return Err(KinematicsError::InvalidConfig {
            what: WHAT.to_string(),
            reason: format!("{} points but {} pixels", points.len(), pixels.len()),
        });
    }
    if points.len() < 4 {
        return Err(too_few(WHAT, 4, points.len()));
    }
    let finite = points
        .iter()
        .all(|p| p.coords.iter().all(|v| v.is_finite()))
        && pixels
            .iter()
            .all(|p| p.coords.iter().all(|v| v.is_finite()));
    if !finite {
        return Err(degenerate(WHAT, "a point or pixel is not finite"));
    }
    let normalized: Vec<Vector2<f64>> = pixels.iter().map(|p| k.normalized(p)).collect();
    let (centroid, axes, sv) = principal_axes(points);
    if sv[1] < 1e-3 * sv[0].max(1e-12) {
        return Err(degenerate(WHAT, "the markers lie on one line"));
    }
    let planar = sv[2] < 0.05 * sv[0];
    if !planar && points.len() < 6 {
        return Err(too_few(
            "camera pose (PnP) from markers not on one plane",
            6,
            points.len(),
        ));
    }
    let mut candidates = Vec::new();
    if planar {
        candidates.extend(planar_pose(points, &normalized, centroid, &axes));
    }
    if points.len() >= 6 && sv[2] > 1e-3 * sv[0] {
        candidates.extend(dlt(points, &normalized));
    }
    let mut best: Option<(Isometry3<f64>, usize, f64)> = None;
    for start in candidates {
        let (pose, iterations) = refine_pnp(start, points, pixels, k);
        let cost = reprojection(&pose, points, pixels, k)
            .map(|r| r.iter().map(|e| e.norm_squared()).sum::<f64>())
            .unwrap_or(f64::INFINITY);
        if best.as_ref().is_none_or(|b| cost < b.2) {
            best = Some((pose, iterations, cost));
        }
    }
    let Some((camera_t_world, iterations, _)) = best else {
        return Err(degenerate(WHAT, "no start pose found"));
    };
    let residuals = reprojection(&camera_t_world, points, pixels, k).ok_or_else(|| {
        degenerate(
            WHAT,
            "no pose puts every marker in front of the camera; check the pixel order",
        )
    })?;
    let residuals_px: Vec<f64> = residuals.iter().map(|e| e.norm()).collect();
    Ok(PnpFit {
        camera_pose: camera_t_world.inverse(),
        rms_px: rms(&residuals_px),
        max_px: max_abs(&residuals_px),
        residuals_px,
        iterations,
        planar,
    })
}

// ---------------------------------------------------------------------------------------------
// Hand-eye

/// The camera's pose on the arm from hand-eye calibration, with the consistency residuals.
#[derive(Debug, Clone)]
pub struct HandEyeFit {
    /// Pose of the camera in the link it is mounted on (X in AX = XB).
    pub camera_in_mount: Isometry3<f64>,
    /// Pose of the target in the arm's base frame (the mean over the views).
    pub target_in_base: Isometry3<f64>,
    /// Per view: distance of that view's target position from the mean (metres).
    pub position_residuals: Vec<f64>,
    /// Per view: angle of that view's target rotation from the mean (radians).
    pub rotation_residuals: Vec<f64>,
}

/// Hand-eye calibration for a camera on the arm (eye in hand, Park-Martin): `mount_poses[i]` is
/// the pose of the mount link in the base (arm forward kinematics) and `target_poses[i]` the
/// pose of a fixed target in the camera (e.g. [`solve_pnp`]'s `camera_pose.inverse()`), for the
/// same instant. Needs at least three views with at least two rotation axes between them.
pub fn hand_eye(
    mount_poses: &[Isometry3<f64>],
    target_poses: &[Isometry3<f64>],
) -> Result<HandEyeFit, KinematicsError> {
    const WHAT: &str = "hand-eye calibration";
    if mount_poses.len() != target_poses.len() {
        return Err(KinematicsError::InvalidConfig {
            what: WHAT.to_string(),
            reason: format!(
                "{} arm poses but {} target poses",
                mount_poses.len(),
                target_poses.len()
            ),
        });
    }
    if mount_poses.len() < 3 {
        return Err(too_few(WHAT, 3, mount_poses.len()));
    }
    // Motion pairs: A = A_j^-1 A_i, B = B_j B_i^-1, A X = X B.
    let mut motions = Vec::new();
    for i in 0..mount_poses.len() {
        for j in (i + 1)..mount_poses.len() {
            let a = mount_poses[j].inverse() * mount_poses[i];
            let b = target_poses[j] * target_poses[i].inverse();
            motions.push((a, b));
        }
    }
    // Rotation: alpha = R_X beta for the rotation vectors; Kabsch on sum beta alpha^T.
    let mut m = Matrix3::<f64>::zeros();
    for (a, b) in &motions {
        let alpha = a.rotation.scaled_axis();
        let beta = b.rotation.scaled_axis();
        m += beta * alpha.transpose();
    }
    let svd = m.svd(true, true);
    let mut sv: Vec<f64> = svd.singular_values.iter().copied().collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    if sv[0] < 1e-6 || sv[1] < 1e-3 * sv[0] {
        return Err(degenerate(
            WHAT,
            "the arm rotated about fewer than two different axes between the views",
        ));
    }
    let r_x = nearest_rotation(&m.transpose());
    // Translation: (R_A - I) t_X = R_X t_B - t_A, least squares.
    let mut ata = Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    for (a, b) in &motions {
        let ra = a.rotation.to_rotation_matrix().into_inner() - Matrix3::identity();
        let rhs = r_x * b.translation.vector - a.translation.vector;
        ata += ra.transpose() * ra;
        atb += ra.transpose() * rhs;
    }
    let t_x = ata
        .cholesky()
        .map(|c| c.solve(&atb))
        .ok_or_else(|| degenerate(WHAT, "the translation is not determined by the motions"))?;
    let x = isometry(&r_x, t_x);
    // Consistency: the target's pose in the base from every view.
    let in_base: Vec<Isometry3<f64>> = mount_poses
        .iter()
        .zip(target_poses)
        .map(|(a, b)| a * x * b)
        .collect();
    let n = in_base.len() as f64;
    let mean_t = in_base
        .iter()
        .map(|p| p.translation.vector)
        .sum::<Vector3<f64>>()
        / n;
    let mean_r = nearest_rotation(
        &in_base
            .iter()
            .map(|p| p.rotation.to_rotation_matrix().into_inner())
            .sum::<Matrix3<f64>>(),
    );
    let target = isometry(&mean_r, mean_t);
    Ok(HandEyeFit {
        camera_in_mount: x,
        target_in_base: target,
        position_residuals: in_base
            .iter()
            .map(|p| (p.translation.vector - mean_t).norm())
            .collect(),
        rotation_residuals: in_base
            .iter()
            .map(|p| p.rotation.angle_to(&target.rotation))
            .collect(),
    })
}

/// How noisy the hand-eye inputs are: the weights of the refinement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandEyeNoise {
    /// Pixel noise, pixels (standard deviation).
    #[serde(default = "default_pixel_noise")]
    pub pixel: f64,
    /// Arm position noise at the mount link, metres (0: the arm poses are exact).
    #[serde(default = "default_arm_translation_noise")]
    pub arm_translation: f64,
    /// Arm orientation noise at the mount link, degrees (0: exact).
    #[serde(default = "default_arm_rotation_noise")]
    pub arm_rotation_deg: f64,
}

fn default_pixel_noise() -> f64 {
    1.0
}
fn default_arm_translation_noise() -> f64 {
    0.001
}
fn default_arm_rotation_noise() -> f64 {
    0.05
}

impl Default for HandEyeNoise {
    fn default() -> HandEyeNoise {
        HandEyeNoise {
            pixel: default_pixel_noise(),
            arm_translation: default_arm_translation_noise(),
            arm_rotation_deg: default_arm_rotation_noise(),
        }
    }
}

/// A hand-eye fit refined on the reprojection error of every target point in every view.
#[derive(Debug, Clone)]
pub struct HandEyeRefined {
    pub fit: HandEyeFit,
    /// Reprojection error per observation (all views), pixels.
    pub residuals_px: Vec<f64>,
    pub rms_px: f64,
    /// RMS of the corrections the refinement made to the arm poses: metres, radians.
    pub arm_correction_rms: (f64, f64),
    pub iterations: usize,
}

/// The arm pose corrected by `d` = [rotation about the link origin (3), translation in the
/// base (3)].
fn correct_mount(pose: &Isometry3<f64>, d: &[f64]) -> Isometry3<f64> {
    Translation3::new(d[3], d[4], d[5])
        * pose
        * UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2]))
}

fn perturb(pose: &Isometry3<f64>, d: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(d[3], d[4], d[5]),
        UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2])),
    ) * pose
}

/// Refine a [`hand_eye`] start (bundle adjustment): Levenberg-Marquardt over the camera's pose
/// in the mount, the target's pose in the base and, when `noise` gives the arm poses an
/// uncertainty, a correction to each arm pose; it minimises the reprojection error of `points`
/// (the target points in the target frame) seen at `pixels[i]` in view `i`, in units of
/// `noise.pixel`, plus the arm corrections in units of their noise.
pub fn refine_hand_eye(
    start: &HandEyeFit,
    mounts: &[Isometry3<f64>],
    points: &[Point3<f64>],
    pixels: &[Vec<Point2<f64>>],
    k: &Intrinsics,
    noise: &HandEyeNoise,
) -> Result<HandEyeRefined, KinematicsError> {
    const WHAT: &str = "hand-eye refinement";
    if mounts.len() != pixels.len() || pixels.iter().any(|p| p.len() != points.len()) {
        return Err(KinematicsError::InvalidConfig {
            what: WHAT.to_string(),
            reason: "every view needs one pixel per target point".to_string(),
        });
    }
    let sigmas = [noise.pixel, noise.arm_translation, noise.arm_rotation_deg];
    if sigmas.iter().any(|s| !s.is_finite() || *s < 0.0) || noise.pixel <= 0.0 {
        return Err(KinematicsError::InvalidConfig {
            what: WHAT.to_string(),
            reason: format!("noise {noise:?}: need pixel > 0 and arm noise >= 0"),
        });
    }
    let arm_free = noise.arm_translation > 0.0 && noise.arm_rotation_deg > 0.0;
    let sigma_r = noise.arm_rotation_deg.to_radians();
    let n_params = 12 + if arm_free { 6 * mounts.len() } else { 0 };
    let pose_of = |params: &[f64]| {
        let x = perturb(&start.camera_in_mount, &params[..6]);
        let t = perturb(&start.target_in_base, &params[6..12]);
        (x, t)
    };
    let per_view = 2 * points.len();
    let n_px = per_view * mounts.len();
    // Weighted pixel residuals of view `i` (pixels / sigma).
    let view_residuals = |i: usize, x: &Isometry3<f64>, t: &Isometry3<f64>, params: &[f64]| {
        let mount = if arm_free {
            correct_mount(&mounts[i], &params[12 + 6 * i..18 + 6 * i])
        } else {
            mounts[i]
        };
        let camera_t_target = (mount * x).inverse() * t;
        let mut out = Vec::with_capacity(per_view);
        for (p, q) in points.iter().zip(&pixels[i]) {
            let e = k.project(&(camera_t_target * p))? - q;
            out.push(e.x / noise.pixel);
            out.push(e.y / noise.pixel);
        }
        Some(out)
    };
    // All residuals: pixels / sigma, then the arm corrections / sigma.
    let residuals = |params: &[f64]| -> Option<Vec<f64>> {
        let (x, t) = pose_of(params);
        let mut out = Vec::with_capacity(n_px + 6 * mounts.len());
        for i in 0..mounts.len() {
            out.extend(view_residuals(i, &x, &t, params)?);
        }
        if arm_free {
            for d in params[12..].chunks(6) {
                out.extend(d[..3].iter().map(|v| v / sigma_r));
                out.extend(d[3..].iter().map(|v| v / noise.arm_translation));
            }
        }
        Some(out)
    };
    let cost = |r: &[f64]| r.iter().map(|e| e * e).sum::<f64>();
    let mut params = vec![0.0; n_params];
    let mut r = residuals(&params)
        .ok_or_else(|| degenerate(WHAT, "the start puts target points behind the camera"))?;
    let mut current = cost(&r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let h = 1e-7;
    let behind = || degenerate(WHAT, "a target point is at the camera plane");
    for _ in 0..50 {
        iterations += 1;
        // Numerical Jacobian (central differences) of the pixel residuals, stored sparsely: the
        // 12 shared columns for every row, and each view's 6 arm columns for its own rows. The
        // parameters are small increments on the start, so one step size suits them all.
        let mut shared = DMatrix::<f64>::zeros(n_px, 12);
        let mut own = DMatrix::<f64>::zeros(n_px, 6);
        let mut probe = params.clone();
        for c in 0..12 {
            probe[c] = params[c] + h;
            let plus = residuals(&probe).ok_or_else(behind)?;
            probe[c] = params[c] - h;
            let minus = residuals(&probe).ok_or_else(behind)?;
            probe[c] = params[c];
            for row in 0..n_px {
                shared[(row, c)] = (plus[row] - minus[row]) / (2.0 * h);
            }
        }
        if arm_free {
            let (x, t) = pose_of(&params);
            for i in 0..mounts.len() {
                for c in 0..6 {
                    let col = 12 + 6 * i + c;
                    probe[col] = params[col] + h;
                    let plus = view_residuals(i, &x, &t, &probe).ok_or_else(behind)?;
                    probe[col] = params[col] - h;
                    let minus = view_residuals(i, &x, &t, &probe).ok_or_else(behind)?;
                    probe[col] = params[col];
                    for j in 0..per_view {
                        own[(i * per_view + j, c)] = (plus[j] - minus[j]) / (2.0 * h);
                    }
                }
            }
        }
        let mut jtj = DMatrix::<f64>::zeros(n_params, n_params);
        let mut jtr = nalgebra::DVector::<f64>::zeros(n_params);
        let mut cols = [0usize; 18];
        let mut vals = [0.0f64; 18];
        for row in 0..n_px {
            let view = row / per_view;
            let mut n = 0;
            for c in 0..12 {
                cols[n] = c;
                vals[n] = shared[(row, c)];
                n += 1;
            }
            if arm_free {
                for c in 0..6 {
                    cols[n] = 12 + 6 * view + c;
                    vals[n] = own[(row, c)];
                    n += 1;
                }
            }
            for a in 0..n {
                jtr[cols[a]] += vals[a] * r[row];
                for b in 0..n {
                    jtj[(cols[a], cols[b])] += vals[a] * vals[b];
                }
            }
        }
        if arm_free {
            // The prior rows: d(correction / sigma) / d(correction) = 1 / sigma.
            for i in 0..mounts.len() {
                for c in 0..6 {
                    let col = 12 + 6 * i + c;
                    let w = if c < 3 {
                        1.0 / sigma_r
                    } else {
                        1.0 / noise.arm_translation
                    };
                    jtj[(col, col)] += w * w;
                    jtr[col] += w * r[n_px + 6 * i + c];
                }
            }
        }
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj.clone();
            for i in 0..n_params {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-9);
            }
            let Some(delta) = a.cholesky().map(|ch| ch.solve(&(-&jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let candidate: Vec<f64> = params
                .iter()
                .zip(delta.iter())
                .map(|(p, d)| p + d)
                .collect();
            if let Some(nr) = residuals(&candidate) {
                let c = cost(&nr);
                if c < current {
                    let done = current - c < 1e-12 * current.max(1e-30) || delta.norm() < 1e-12;
                    params = candidate;
                    r = nr;
                    current = c;
                    lambda = (lambda / 10.0).max(1e-12);
                    improved = !done;
                    break;
                }
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let residuals_px: Vec<f64> = r[..n_px]
        .chunks(2)
        .map(|e| noise.pixel * (e[0] * e[0] + e[1] * e[1]).sqrt())
        .collect();
    let arm_correction_rms = if arm_free {
        let (mut rot, mut tr) = (Vec::new(), Vec::new());
        for d in params[12..].chunks(6) {
            rot.push(Vector3::new(d[0], d[1], d[2]).norm());
            tr.push(Vector3::new(d[3], d[4], d[5]).norm());
        }
        (rms(&tr), rms(&rot))
    } else {
        (0.0, 0.0)
    };
    let (x, t) = pose_of(&params);
    let fit = HandEyeFit {
        camera_in_mount: x,
        target_in_base: t,
        position_residuals: start.position_residuals.clone(),
        rotation_residuals: start.rotation_residuals.clone(),
    };
    Ok(HandEyeRefined {
        rms_px: rms(&residuals_px),
        residuals_px,
        arm_correction_rms,
        iterations,
        fit,
    })
}

// ---------------------------------------------------------------------------------------------
// Observation files

fn default_table() -> String {
    "table".to_string()
}
fn default_camera() -> String {
    "camera".to_string()
}
fn default_base() -> String {
    "base".to_string()
}

/// `teamtree calibrate table` input:
///
/// ```yaml
/// frame: table          # the frame to fit (default: table)
/// parent: base          # the frame the points are measured in, origin at the robot base (default: base)
/// points:               # 3 or more points on the table top, metres; the first is the origin,
///   - [0.70, 0.30, -0.20]   # the x axis points from it toward the second
///   - [0.70, -0.30, -0.20]
///   - [1.00, 0.00, -0.20]
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableObservations {
    #[serde(default = "default_table")]
    pub frame: String,
    #[serde(default = "default_base")]
    pub parent: String,
    pub points: Vec<[f64; 3]>,
    /// Where the frame's origin is and a point on its x axis (both projected onto the fitted
    /// plane), when the points give only the plane (touched at marks); default: the first
    /// point and the next one 1 cm or more away.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_toward: Option<[f64; 3]>,
}

/// One marker seen by a fixed camera.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerObservation {
    /// A name for the reports (default: its index).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// Where the marker is in the parent frame, metres.
    pub position: [f64; 3],
    /// Where the camera sees it, pixels (u right, v down).
    pub pixel: [f64; 2],
}

/// One view of the target by a camera on the arm.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandEyeView {
    /// Pose of the mount link in the base at that instant (arm forward kinematics).
    pub arm_pose: PoseEntry,
    /// Pixels of the target points, in the order of `target`.
    pub pixels: Vec<[f64; 2]>,
}

/// `teamtree calibrate camera` input: either `markers` (a fixed camera; PnP gives the camera's
/// pose in `parent`) or `target` + `views` (a camera on the arm: PnP per view, then hand-eye
/// gives the camera's pose in `parent`, the link it is mounted on).
///
/// ```yaml
/// frame: camera                 # default: camera
/// parent: base                  # fixed camera: the frame of the marker positions (default: base)
/// intrinsics: {fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0}
/// markers:                      # 4+ on one plane or 6+ anywhere
///   - {id: m0, position: [0.6, 0.2, -0.2], pixel: [301.5, 187.0]}
/// # or, for a camera on the arm (parent: the mount link, e.g. left_hand):
/// # target: [[0, 0, 0], [0.03, 0, 0], ...]    # target points in the target's own frame
/// # views:                                     # 3+ views, rotating about 2+ axes
/// #   - arm_pose: {translation: [..], quaternion: [x, y, z, w]}   # or rpy: [..]
/// #     pixels: [[u, v], ...]
/// # noise: {pixel: 1.0, arm_translation: 0.001, arm_rotation_deg: 0.05}   # optional weights
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraObservations {
    #[serde(default = "default_camera")]
    pub frame: String,
    #[serde(default = "default_base")]
    pub parent: String,
    pub intrinsics: Intrinsics,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub markers: Option<Vec<MarkerObservation>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<Vec<[f64; 3]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub views: Option<Vec<HandEyeView>>,
    /// Noise of the hand-eye inputs (weights of the refinement; default 1 px, 1 mm, 0.05 deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<HandEyeNoise>,
}

/// One calibrated frame, with report lines (residuals) for people.
#[derive(Debug, Clone)]
pub struct Calibration {
    pub frame: String,
    pub parent: String,
    /// Pose of `frame` in `parent`.
    pub pose: Isometry3<f64>,
    pub report: Vec<String>,
    /// How it was solved (`table plane fit`, `PnP`, `hand-eye`), the number of views (camera
    /// poses: 1 for a fixed camera; points for the table) and the residual in one line, for
    /// the frames file.
    pub method: String,
    pub views: usize,
    pub residual: String,
    /// RMS reprojection error of a camera calibration (pixels); `None` for the table.
    pub reprojection_px: Option<f64>,
}

impl Calibration {
    /// Put the calibrated frame into `tree` (its parent must be there), recording how and
    /// when (`secs` since the Unix epoch) it was measured.
    pub fn apply(&self, tree: &mut FrameTree, secs: u64) -> Result<(), KinematicsError> {
        let record = crate::frames::CalibrationRecord {
            date: crate::frames::utc_date(secs),
            method: self.method.clone(),
            views: self.views,
            residual: self.residual.clone(),
        };
        tree.set_calibrated(&self.frame, &self.parent, self.pose, record)
    }
}

fn parse<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, KinematicsError> {
    serde_saphyr::from_str(text).map_err(|e| KinematicsError::Yaml {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Read a file for [`calibrate_table_yaml`] / [`calibrate_camera_yaml`].
pub fn read_text(path: &Path) -> Result<String, KinematicsError> {
    std::fs::read_to_string(path).map_err(|e| KinematicsError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

fn describe(pose: &Isometry3<f64>) -> String {
    let t = pose.translation.vector;
    let (r, p, y) = pose.rotation.euler_angles();
    format!(
        "xyz [{:.4}, {:.4}, {:.4}] m, rpy [{:.2}, {:.2}, {:.2}] deg",
        t.x,
        t.y,
        t.z,
        r.to_degrees(),
        p.to_degrees(),
        y.to_degrees()
    )
}

/// Fit the table from a [`TableObservations`] YAML text; `path` names it in errors.
pub fn calibrate_table_yaml(text: &str, path: &Path) -> Result<Calibration, KinematicsError> {
    calibrate_table(parse(text, path)?)
}

/// Fit the table from measured points.
pub fn calibrate_table(obs: TableObservations) -> Result<Calibration, KinematicsError> {
    let points: Vec<Point3<f64>> = obs.points.iter().map(|p| Point3::from(*p)).collect();
    let anchor = match (obs.origin, obs.x_toward) {
        (Some(o), Some(x)) => Some((Point3::from(o), Point3::from(x))),
        (None, None) => None,
        _ => {
            return Err(KinematicsError::InvalidConfig {
                what: "table observations".into(),
                reason: "give both `origin` and `x_toward`, or neither".into(),
            })
        }
    };
    let fit = fit_table_anchored(&points, anchor)?;
    let report = vec![
        format!(
            "table fit: {} points, plane residual rms {:.2} mm, max {:.2} mm",
            points.len(),
            fit.rms * 1e3,
            fit.max * 1e3
        ),
        format!("{} in {}: {}", obs.frame, obs.parent, describe(&fit.pose)),
    ];
    Ok(Calibration {
        frame: obs.frame,
        parent: obs.parent,
        pose: fit.pose,
        report,
        method: "table plane fit".into(),
        reprojection_px: None,
        views: points.len(),
        residual: format!(
            "plane residual rms {:.2} mm, max {:.2} mm",
            fit.rms * 1e3,
            fit.max * 1e3
        ),
    })
}

/// Calibrate a camera from a [`CameraObservations`] YAML text; `path` names it in errors.
pub fn calibrate_camera_yaml(text: &str, path: &Path) -> Result<Calibration, KinematicsError> {
    calibrate_camera(parse(text, path)?, &path.display().to_string())
}

/// Calibrate a camera from observations; `source` names them in errors.
pub fn calibrate_camera(
    obs: CameraObservations,
    source: &str,
) -> Result<Calibration, KinematicsError> {
    let bad = |reason: &str| KinematicsError::InvalidConfig {
        what: format!("camera observations in {source}"),
        reason: reason.to_string(),
    };
    match (&obs.markers, &obs.target, &obs.views) {
        (Some(markers), None, None) => {
            let points: Vec<Point3<f64>> =
                markers.iter().map(|m| Point3::from(m.position)).collect();
            let pixels: Vec<Point2<f64>> = markers.iter().map(|m| Point2::from(m.pixel)).collect();
            let fit = solve_pnp(&points, &pixels, &obs.intrinsics)?;
            let mut report = vec![format!(
                "camera PnP ({} markers{}): reprojection rms {:.3} px, max {:.3} px, {} LM iterations",
                markers.len(),
                if fit.planar { ", on one plane" } else { "" },
                fit.rms_px,
                fit.max_px,
                fit.iterations
            )];
            if let Some((i, worst)) = fit
                .residuals_px
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
            {
                let id = markers[i].id.clone().unwrap_or_else(|| format!("#{i}"));
                report.push(format!("worst marker: {id} ({worst:.3} px)"));
            }
            report.push(format!(
                "{} in {}: {}",
                obs.frame,
                obs.parent,
                describe(&fit.camera_pose)
            ));
            Ok(Calibration {
                frame: obs.frame,
                parent: obs.parent,
                pose: fit.camera_pose,
                report,
                method: "PnP".into(),
                reprojection_px: Some(fit.rms_px),
                views: 1,
                residual: format!(
                    "reprojection rms {:.3} px, max {:.3} px over {} points",
                    fit.rms_px,
                    fit.max_px,
                    markers.len()
                ),
            })
        }
        (None, Some(target), Some(views)) => {
            let points: Vec<Point3<f64>> = target.iter().map(|p| Point3::from(*p)).collect();
            let mut mounts = Vec::with_capacity(views.len());
            let mut seen = Vec::with_capacity(views.len());
            let mut px_rms = Vec::with_capacity(views.len());
            for (i, view) in views.iter().enumerate() {
                if view.pixels.len() != points.len() {
                    return Err(bad(&format!(
                        "view {i} has {} pixels for {} target points",
                        view.pixels.len(),
                        points.len()
                    )));
                }
                let pixels: Vec<Point2<f64>> =
                    view.pixels.iter().map(|p| Point2::from(*p)).collect();
                let fit = solve_pnp(&points, &pixels, &obs.intrinsics).map_err(|e| {
                    KinematicsError::Degenerate {
                        what: format!("view {i}"),
                        reason: e.to_string(),
                    }
                })?;
                mounts.push(
                    view.arm_pose
                        .to_isometry(&format!("arm_pose of view {i}"))?,
                );
                seen.push(fit.camera_pose.inverse());
                px_rms.push(fit.rms_px);
            }
            let linear = hand_eye(&mounts, &seen)?;
            let all_pixels: Vec<Vec<Point2<f64>>> = views
                .iter()
                .map(|v| v.pixels.iter().map(|p| Point2::from(*p)).collect())
                .collect();
            let noise = obs.noise.unwrap_or_default();
            let refined = refine_hand_eye(
                &linear,
                &mounts,
                &points,
                &all_pixels,
                &obs.intrinsics,
                &noise,
            )?;
            let fit = &refined.fit;
            let report = vec![
                format!(
                    "hand-eye ({} views of {} target points): per-view PnP reprojection rms {:.3} px (worst view {:.3} px)",
                    views.len(),
                    points.len(),
                    rms(&px_rms),
                    max_abs(&px_rms)
                ),
                format!(
                    "linear (Park-Martin) target consistency across views: position rms {:.2} mm (max {:.2}), rotation rms {:.3} deg (max {:.3})",
                    rms(&linear.position_residuals) * 1e3,
                    max_abs(&linear.position_residuals) * 1e3,
                    rms(&linear.rotation_residuals).to_degrees(),
                    max_abs(&linear.rotation_residuals).to_degrees()
                ),
                format!(
                    "refined: reprojection rms {:.3} px (max {:.3} px), arm pose corrections rms {:.2} mm, {:.3} deg, {} iterations; moved {:.2} mm, {:.3} deg from the linear solution",
                    refined.rms_px,
                    max_abs(&refined.residuals_px),
                    refined.arm_correction_rms.0 * 1e3,
                    refined.arm_correction_rms.1.to_degrees(),
                    refined.iterations,
                    (fit.camera_in_mount.translation.vector
                        - linear.camera_in_mount.translation.vector)
                        .norm()
                        * 1e3,
                    fit.camera_in_mount
                        .rotation
                        .angle_to(&linear.camera_in_mount.rotation)
                        .to_degrees()
                ),
                format!("target in the arm base: {}", describe(&fit.target_in_base)),
                format!(
                    "{} in {}: {}",
                    obs.frame,
                    obs.parent,
                    describe(&fit.camera_in_mount)
                ),
            ];
            Ok(Calibration {
                frame: obs.frame,
                parent: obs.parent,
                pose: fit.camera_in_mount,
                report,
                method: "hand-eye (Park-Martin, refined)".into(),
                reprojection_px: Some(refined.rms_px),
                views: views.len(),
                residual: format!(
                    "reprojection rms {:.3} px, max {:.3} px; target consistency {:.2} mm, {:.3} deg rms",
                    refined.rms_px,
                    max_abs(&refined.residuals_px),
                    rms(&linear.position_residuals) * 1e3,
                    rms(&linear.rotation_residuals).to_degrees()
                ),
            })
        }
        (None, None, None) => Err(bad(
            "give `markers` (fixed camera) or `target` and `views` (camera on the arm)",
        )),
        (Some(_), _, _) => Err(bad(
            "give either `markers` or `target` and `views`, not both",
        )),
        _ => Err(bad("a camera on the arm needs both `target` and `views`")),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::Rng;

    pub const K: Intrinsics = Intrinsics {
        fx: 600.0,
        fy: 600.0,
        cx: 320.0,
        cy: 240.0,
    };

    fn noise3(rng: &mut Rng, sigma: f64) -> Vector3<f64> {
        Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sigma
    }

    /// Position error (m) and rotation error (rad) of `got` against `truth`.
    fn error(got: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
        (
            (got.translation.vector - truth.translation.vector).norm(),
            got.rotation.angle_to(&truth.rotation),
        )
    }

    /// OpenCV-convention camera at `eye` looking at `at` (y down toward -z of the world).
    fn look_at(eye: Point3<f64>, at: Point3<f64>, roll: f64) -> Isometry3<f64> {
        let z = (at - eye).normalize();
        let x = z.cross(&Vector3::z()).normalize();
        let y = z.cross(&x);
        let r = Matrix3::from_columns(&[x, y, z]);
        isometry(&r, eye.coords) * UnitQuaternion::from_euler_angles(0.0, 0.0, roll)
    }

    fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(xyz[0], xyz[1], xyz[2]),
            UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
        )
    }

    // --- table -------------------------------------------------------------------------------

    pub fn table_truth() -> Isometry3<f64> {
        pose([0.8, 0.1, -0.25], [0.02, -0.01, 0.3])
    }

    /// 12 noisy points on the table (first at its origin, second 0.6 m along its x axis).
    pub fn table_points(seed: u64, sigma: f64) -> Vec<Point3<f64>> {
        let mut rng = Rng::new(seed);
        let truth = table_truth();
        let mut local = vec![Point3::origin(), Point3::new(0.6, 0.0, 0.0)];
        for _ in 0..10 {
            local.push(Point3::new(
                rng.range_f64(-0.3, 0.5),
                rng.range_f64(-0.4, 0.4),
                0.0,
            ));
        }
        local
            .iter()
            .map(|p| truth * p + noise3(&mut rng, sigma))
            .collect()
    }

    #[test]
    fn table_fit_recovers_ground_truth() {
        let exact = fit_table(&table_points(1, 0.0)).expect("fit");
        let (dp, dr) = error(&exact.pose, &table_truth());
        assert!(dp < 1e-9 && dr < 1e-9 && exact.rms < 1e-9, "{dp} {dr}");
        let (mut worst_p, mut worst_r) = (0.0f64, 0.0f64);
        for seed in 1..=20 {
            let fit = fit_table(&table_points(seed, 0.001)).expect("fit");
            let (dp, dr) = error(&fit.pose, &table_truth());
            worst_p = worst_p.max(dp);
            worst_r = worst_r.max(dr);
            assert!(fit.rms < 0.002, "seed {seed}: plane rms {}", fit.rms);
        }
        println!(
            "table, 12 points, 1 mm noise, 20 seeds: worst origin error {:.2} mm, worst rotation error {:.3} deg",
            worst_p * 1e3,
            worst_r.to_degrees()
        );
        assert!(worst_p < 0.005 && worst_r.to_degrees() < 0.5);
    }

    #[test]
    fn table_z_points_toward_the_base() {
        let fit = fit_table(&table_points(3, 0.0)).expect("fit");
        // The base (origin) is above the table: it is on the +z side of the table frame.
        let base_in_table = fit.pose.inverse() * Point3::origin();
        assert!(base_in_table.z > 0.0);
        // Points listed upside down give the same normal.
        let mut flipped = table_points(3, 0.0);
        flipped.swap(2, 5);
        let again = fit_table(&flipped).expect("fit");
        assert!(again.pose.rotation.angle_to(&fit.pose.rotation) < 1e-9);
    }

    #[test]
    fn table_fit_rejects_bad_input() {
        let pts = table_points(1, 0.0);
        assert!(matches!(
            fit_table(&pts[..2]),
            Err(KinematicsError::TooFewObservations {
                needed: 3,
                got: 2,
                ..
            })
        ));
        let line: Vec<Point3<f64>> = (0..5)
            .map(|i| Point3::new(i as f64 * 0.1, 0.0, 0.0))
            .collect();
        assert!(matches!(
            fit_table(&line),
            Err(KinematicsError::Degenerate { .. })
        ));
    }

    // --- PnP ---------------------------------------------------------------------------------

    pub fn camera_truth() -> Isometry3<f64> {
        look_at(
            Point3::new(0.45, 0.05, 0.35),
            Point3::new(0.8, 0.0, -0.2),
            0.1,
        )
    }

    /// Markers (planar: 25 on the table top; else 24 in a box, all in the image) and their pixels, with `mm`
    /// millimetres of noise on the positions and `px` pixels on the pixels.
    pub fn markers(
        seed: u64,
        planar: bool,
        mm: f64,
        px: f64,
    ) -> (Vec<Point3<f64>>, Vec<Point2<f64>>) {
        let mut rng = Rng::new(seed);
        let camera_t_world = camera_truth().inverse();
        let mut pts = Vec::new();
        let mut pix = Vec::new();
        let mut i = 0;
        while pts.len() < if planar { 25 } else { 24 } {
            i += 1;
            let i = i - 1;
            let p = if planar {
                Point3::new(
                    0.6 + 0.1 * (i % 5) as f64,
                    -0.2 + 0.1 * (i / 5) as f64,
                    -0.2,
                )
            } else {
                Point3::new(
                    rng.range_f64(0.55, 1.1),
                    rng.range_f64(-0.35, 0.35),
                    rng.range_f64(-0.25, 0.05),
                )
            };
            let q = K.project(&(camera_t_world * p)).expect("in front");
            if !(q.x > 0.0 && q.x < 640.0 && q.y > 0.0 && q.y < 480.0) {
                assert!(!planar, "planar marker {i} is outside the image: {q}");
                continue;
            }
            pts.push(p + noise3(&mut rng, mm * 1e-3));
            pix.push(q + Vector2::new(rng.normal(), rng.normal()) * px);
        }
        (pts, pix)
    }

    #[test]
    fn pnp_is_exact_without_noise() {
        for planar in [false, true] {
            let (pts, pix) = markers(7, planar, 0.0, 0.0);
            let fit = solve_pnp(&pts, &pix, &K).expect("pnp");
            let (dp, dr) = error(&fit.camera_pose, &camera_truth());
            assert_eq!(fit.planar, planar);
            assert!(
                dp < 1e-8 && dr < 1e-8 && fit.rms_px < 1e-6,
                "{planar}: {dp} {dr}"
            );
        }
    }

    #[test]
    fn pnp_meets_the_bounds_at_1mm_1px() {
        let mut worst = Vec::new();
        for planar in [false, true] {
            let (mut worst_p, mut worst_r, mut worst_px) = (0.0f64, 0.0f64, 0.0f64);
            for seed in 1..=20 {
                let (pts, pix) = markers(seed, planar, 1.0, 1.0);
                let fit = solve_pnp(&pts, &pix, &K).expect("pnp");
                let (dp, dr) = error(&fit.camera_pose, &camera_truth());
                worst_p = worst_p.max(dp);
                worst_r = worst_r.max(dr);
                worst_px = worst_px.max(fit.rms_px);
            }
            println!(
                "pnp {}, 1 mm + 1 px noise, 20 seeds: worst reprojection rms {:.2} px, worst position error {:.2} mm, worst rotation error {:.3} deg",
                if planar { "25 markers on the table" } else { "24 markers in 3D" },
                worst_px,
                worst_p * 1e3,
                worst_r.to_degrees()
            );
            worst.push((worst_p, worst_r, worst_px));
        }
        // Markers off the table plane meet the goal (5 mm, 0.5 degrees). Loose markers all on
        // the table plane, each placed to 1 mm, do not quite (the tilt of a plane seen
        // obliquely trades against the camera's position): their bound is 10 mm, 1 degree. A
        // printed board on that plane meets the goal (pnp_on_a_printed_board_meets_the_bounds).
        let (p, r, px) = worst[0];
        assert!(
            p < 0.005 && r.to_degrees() < 0.5 && px < 3.0,
            "3D: {p} {r} {px}"
        );
        let (p, r, px) = worst[1];
        assert!(
            p < 0.010 && r.to_degrees() < 1.0 && px < 3.0,
            "planar: {p} {r} {px}"
        );
    }

    /// The corners of a printed board of 5 x 5 markers of 6 cm (10 cm apart) on the table top,
    /// where [`markers`] puts its 25 planar markers, printed to 0.1 mm, seen with `px` pixels
    /// of noise.
    fn board_corners(seed: u64, px: f64) -> (Vec<Point3<f64>>, Vec<Point2<f64>>) {
        let mut rng = Rng::new(seed);
        let camera_t_world = camera_truth().inverse();
        let (mut pts, mut pix) = (Vec::new(), Vec::new());
        for i in 0..25 {
            let c = Point3::new(
                0.6 + 0.1 * (i % 5) as f64,
                -0.2 + 0.1 * (i / 5) as f64,
                -0.2,
            );
            for (dx, dy) in [(-0.03, 0.03), (0.03, 0.03), (0.03, -0.03), (-0.03, -0.03)] {
                let p = c + Vector3::new(dx, dy, 0.0);
                let q = K.project(&(camera_t_world * p)).expect("in front");
                let printed = Vector3::new(rng.normal(), rng.normal(), 0.0) * 1e-4;
                pts.push(p + printed);
                pix.push(q + Vector2::new(rng.normal(), rng.normal()) * px);
            }
        }
        (pts, pix)
    }

    #[test]
    fn pnp_on_a_printed_board_meets_the_bounds_at_1px() {
        // The case the loose markers miss (all on the table plane, 1 mm + 1 px: 6.9 mm, 0.62
        // degrees): a board's known geometry gives four exactly placed corners per marker.
        let (mut worst_p, mut worst_r) = (0.0f64, 0.0f64);
        for seed in 1..=20 {
            let (pts, pix) = board_corners(seed, 1.0);
            let fit = solve_pnp(&pts, &pix, &K).expect("pnp");
            assert!(fit.planar);
            let (dp, dr) = error(&fit.camera_pose, &camera_truth());
            worst_p = worst_p.max(dp);
            worst_r = worst_r.max(dr);
        }
        println!(
            "pnp on a 5x5 board on the table (100 corners, 0.1 mm print, 1 px noise), 20 seeds: worst position error {:.2} mm, worst rotation error {:.3} deg",
            worst_p * 1e3,
            worst_r.to_degrees()
        );
        assert!(
            worst_p < 0.005 && worst_r.to_degrees() < 0.5,
            "{worst_p} {worst_r}"
        );
    }

    #[test]
    fn pnp_rejects_bad_input() {
        let (pts, pix) = markers(1, false, 0.0, 0.0);
        assert!(matches!(
            solve_pnp(&pts[..3], &pix[..3], &K),
            Err(KinematicsError::TooFewObservations { .. })
        ));
        assert!(solve_pnp(&pts, &pix[..5], &K).is_err());
        let bad_k = Intrinsics { fx: -1.0, ..K };
        assert!(matches!(
            solve_pnp(&pts, &pix, &bad_k),
            Err(KinematicsError::InvalidConfig { .. })
        ));
    }

    // --- hand-eye ----------------------------------------------------------------------------

    pub fn x_truth() -> Isometry3<f64> {
        pose([0.03, -0.05, 0.08], [0.1, -0.05, 1.6])
    }

    pub fn board_truth() -> Isometry3<f64> {
        pose([0.75, 0.05, -0.2], [0.0, 0.0, 0.4])
    }

    /// 9 x 7 corners, 4 cm apart (an A3 board), in the board frame.
    pub fn board_points() -> Vec<Point3<f64>> {
        (0..63)
            .map(|i| Point3::new(0.04 * (i % 9) as f64, 0.04 * (i / 9) as f64, 0.0))
            .collect()
    }

    /// Views: (noisy mount pose in base, noisy pixels of the board).
    pub fn views(
        seed: u64,
        mm: f64,
        arm_deg: f64,
        px: f64,
    ) -> Vec<(Isometry3<f64>, Vec<Point2<f64>>)> {
        let mut rng = Rng::new(seed);
        let center = board_truth() * Point3::new(0.16, 0.12, 0.0);
        let board = board_points();
        (0..20)
            .map(|_| {
                let tilt = rng.range_f64(10f64.to_radians(), 45f64.to_radians());
                let az = rng.range_f64(0.0, std::f64::consts::TAU);
                let dir = Vector3::new(tilt.sin() * az.cos(), tilt.sin() * az.sin(), tilt.cos());
                let eye = center + dir * rng.range_f64(0.4, 0.55);
                let at = center + noise3(&mut rng, 0.02);
                let camera = look_at(eye, at, rng.range_f64(-1.5, 1.5));
                let mount = camera * x_truth().inverse();
                // Arm error: a position error in the base and an orientation error at the link.
                let noisy_mount = Translation3::from(noise3(&mut rng, mm * 1e-3))
                    * mount
                    * UnitQuaternion::from_scaled_axis(noise3(&mut rng, arm_deg.to_radians()));
                let camera_t_board = camera.inverse() * board_truth();
                let pixels = board
                    .iter()
                    .map(|p| {
                        let q = K.project(&(camera_t_board * p)).expect("in front");
                        q + Vector2::new(rng.normal(), rng.normal()) * px
                    })
                    .collect();
                (noisy_mount, pixels)
            })
            .collect()
    }

    /// Linear (Park-Martin) and refined hand-eye fits of `views`.
    fn run_hand_eye_both(
        views: &[(Isometry3<f64>, Vec<Point2<f64>>)],
    ) -> (HandEyeFit, HandEyeRefined) {
        let board = board_points();
        let seen: Vec<Isometry3<f64>> = views
            .iter()
            .map(|(_, px)| {
                solve_pnp(&board, px, &K)
                    .expect("pnp")
                    .camera_pose
                    .inverse()
            })
            .collect();
        let mounts: Vec<Isometry3<f64>> = views.iter().map(|v| v.0).collect();
        let linear = hand_eye(&mounts, &seen).expect("hand-eye");
        let pixels: Vec<Vec<Point2<f64>>> = views.iter().map(|v| v.1.clone()).collect();
        let refined = refine_hand_eye(
            &linear,
            &mounts,
            &board,
            &pixels,
            &K,
            &HandEyeNoise::default(),
        )
        .expect("refine");
        (linear, refined)
    }

    fn run_hand_eye(views: &[(Isometry3<f64>, Vec<Point2<f64>>)]) -> HandEyeFit {
        run_hand_eye_both(views).1.fit
    }

    #[test]
    fn hand_eye_is_exact_without_noise() {
        let fit = run_hand_eye(&views(5, 0.0, 0.0, 0.0));
        let (dp, dr) = error(&fit.camera_in_mount, &x_truth());
        assert!(dp < 1e-7 && dr < 1e-7, "{dp} {dr}");
        let (dp, dr) = error(&fit.target_in_base, &board_truth());
        assert!(dp < 1e-7 && dr < 1e-7, "{dp} {dr}");
    }

    #[test]
    fn hand_eye_meets_the_bounds_at_1mm_1px() {
        let (mut worst_p, mut worst_r, mut worst_res) = (0.0f64, 0.0f64, 0.0f64);
        for seed in 1..=10 {
            let fit = run_hand_eye(&views(seed, 1.0, 0.05, 1.0));
            let (dp, dr) = error(&fit.camera_in_mount, &x_truth());
            worst_p = worst_p.max(dp);
            worst_r = worst_r.max(dr);
            worst_res = worst_res.max(rms(&fit.position_residuals));
        }
        println!(
            "hand-eye, 20 views of a 9x7 board (4 cm), 1 mm + 0.05 deg arm noise, 1 px noise, 10 seeds: worst target consistency rms {:.2} mm, worst position error {:.2} mm, worst rotation error {:.3} deg",
            worst_res * 1e3,
            worst_p * 1e3,
            worst_r.to_degrees()
        );
        assert!(worst_p < 0.005 && worst_r.to_degrees() < 0.5);
    }

    #[test]
    fn hand_eye_rejects_one_axis() {
        let board = board_truth();
        let mounts: Vec<Isometry3<f64>> = (0..4)
            .map(|i| pose([0.5, 0.0, 0.3], [0.0, 0.0, 0.3 * i as f64]))
            .collect();
        let seen: Vec<Isometry3<f64>> = mounts
            .iter()
            .map(|m| (m * x_truth()).inverse() * board)
            .collect();
        assert!(matches!(
            hand_eye(&mounts, &seen),
            Err(KinematicsError::Degenerate { .. })
        ));
        assert!(matches!(
            hand_eye(&mounts[..2], &seen[..2]),
            Err(KinematicsError::TooFewObservations { .. })
        ));
    }
}

#[cfg(test)]
mod file_tests {
    //! The observation files end to end, and the example files in examples/calibration/.
    use super::tests::*;
    use super::*;
    use std::fmt::Write as _;

    fn f3(p: &Point3<f64>) -> String {
        format!("[{:.4}, {:.4}, {:.4}]", p.x, p.y, p.z)
    }

    fn ground_truth_comment(what: &str, pose: &Isometry3<f64>) -> String {
        format!("# ground truth: {what}: {}\n", describe(pose))
    }

    pub fn table_yaml() -> String {
        let mut out = String::from(
            "# Synthetic table observations for `teamtree calibrate table`: 12 points measured on the\n\
             # table top in the base frame (1 mm noise per coordinate, seed 1). The first point is the\n\
             # table origin, the second lies along its x axis.\n",
        );
        out += &ground_truth_comment("table in base", &table_truth());
        out += "frame: table\nparent: base\npoints:\n";
        for p in table_points(1, 0.001) {
            let _ = writeln!(out, "  - {}", f3(&p));
        }
        out
    }

    pub fn camera_fixed_yaml() -> String {
        let (pts, pix) = markers(1, false, 1.0, 1.0);
        let mut out = String::from(
            "# Synthetic observations for `teamtree calibrate camera`, fixed camera: 24 markers at known\n\
             # positions in the base frame (1 mm noise) and where the camera sees them (1 px noise, seed 1).\n",
        );
        out += &ground_truth_comment("camera in base", &camera_truth());
        out += "frame: camera\nparent: base\nintrinsics: {fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0}\nmarkers:\n";
        for (i, (p, q)) in pts.iter().zip(&pix).enumerate() {
            let _ = writeln!(
                out,
                "  - {{id: m{i}, position: {}, pixel: [{:.2}, {:.2}]}}",
                f3(p),
                q.x,
                q.y
            );
        }
        out
    }

    pub fn camera_on_arm_yaml() -> String {
        let mut out = String::from(
            "# Synthetic observations for `teamtree calibrate camera`, camera on the arm: 20 views of a\n\
             # 9 x 7 board (4 cm squares); arm poses of the mount link with 1 mm + 0.05 deg noise, board\n\
             # corners with 1 px noise (seed 1).\n",
        );
        out += &ground_truth_comment("camera in left_hand", &x_truth());
        out += &ground_truth_comment("board in base", &board_truth());
        out += "frame: camera\nparent: left_hand\nintrinsics: {fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0}\n";
        out += "noise: {pixel: 1.0, arm_translation: 0.001, arm_rotation_deg: 0.05}\ntarget:\n";
        for p in board_points() {
            let _ = writeln!(out, "  - {}", f3(&p));
        }
        out += "views:\n";
        for (mount, px) in views(1, 1.0, 0.05, 1.0) {
            let t = mount.translation.vector;
            let q = mount.rotation.quaternion();
            let _ = writeln!(
                out,
                "  - arm_pose: {{translation: [{:.6}, {:.6}, {:.6}], quaternion: [{:.8}, {:.8}, {:.8}, {:.8}]}}",
                t.x, t.y, t.z, q.i, q.j, q.k, q.w
            );
            let pixels: Vec<String> = px
                .iter()
                .map(|p| format!("[{:.2}, {:.2}]", p.x, p.y))
                .collect();
            let _ = writeln!(out, "    pixels: [{}]", pixels.join(", "));
        }
        out
    }

    fn check(c: &Calibration, truth: &Isometry3<f64>, mm: f64, deg: f64) {
        let dp = (c.pose.translation.vector - truth.translation.vector).norm();
        let dr = c.pose.rotation.angle_to(&truth.rotation);
        for line in &c.report {
            println!("{line}");
        }
        println!(
            "error against ground truth: {:.2} mm, {:.3} deg",
            dp * 1e3,
            dr.to_degrees()
        );
        assert!(dp < mm * 1e-3 && dr.to_degrees() < deg, "{dp} {dr}");
    }

    #[test]
    fn files_calibrate_and_write_frames() {
        let here = Path::new("<test>");
        let table = calibrate_table_yaml(&table_yaml(), here).expect("table");
        check(&table, &table_truth(), 5.0, 0.5);
        let fixed = calibrate_camera_yaml(&camera_fixed_yaml(), here).expect("camera");
        check(&fixed, &camera_truth(), 5.0, 0.5);
        let mut tree = FrameTree::new("base");
        table.apply(&mut tree, 0).expect("table frame");
        fixed.apply(&mut tree, 0).expect("camera frame");
        let back = FrameTree::from_yaml(&tree.to_yaml_with_header(&table.report)).expect("reads");
        let p = back.transform("camera", "table").expect("frames");
        let q = tree.transform("camera", "table").expect("frames");
        assert!((p.translation.vector - q.translation.vector).norm() < 1e-12);

        let on_arm = calibrate_camera_yaml(&camera_on_arm_yaml(), here).expect("hand-eye");
        check(&on_arm, &x_truth(), 5.0, 0.5);
        assert_eq!(on_arm.parent, "left_hand");
    }

    #[test]
    fn files_report_bad_input() {
        let here = Path::new("obs.yaml");
        let e = calibrate_table_yaml("points: [[0, 0, 0], [1, 0, 0]]\n", here).expect_err("2");
        assert!(
            matches!(e, KinematicsError::TooFewObservations { .. }),
            "{e}"
        );
        let e =
            calibrate_table_yaml("points: [[0, 0, 0]]\ncolour: red\n", here).expect_err("field");
        assert!(e.to_string().contains("obs.yaml"), "{e}");
        let k = "intrinsics: {fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0}\n";
        let e = calibrate_camera_yaml(k, here).expect_err("nothing observed");
        assert!(e.to_string().contains("markers"), "{e}");
        let both = format!("{k}markers: []\ntarget: []\nviews: []\n");
        assert!(calibrate_camera_yaml(&both, here).is_err());
        let bad_view = format!(
            "{k}target: [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]]\nviews:\n  - arm_pose: {{}}\n    pixels: [[1, 2]]\n"
        );
        let e = calibrate_camera_yaml(&bad_view, here).expect_err("pixel count");
        assert!(e.to_string().contains("view 0"), "{e}");
    }

    /// Writes examples/calibration/*.yaml: `cargo test -p teamtree-kinematics --lib
    /// write_example_files -- --ignored`.
    #[test]
    #[ignore]
    fn write_example_files() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/calibration");
        std::fs::create_dir_all(&dir).expect("examples folder");
        for (name, text) in [
            ("table.yaml", table_yaml()),
            ("camera_fixed.yaml", camera_fixed_yaml()),
            ("camera_on_arm.yaml", camera_on_arm_yaml()),
        ] {
            std::fs::write(dir.join(name), text).expect("write example");
        }
    }
}
