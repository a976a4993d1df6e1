use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use teamtree_hal::JointLimit;
use teamtree_urdf::{Chain, Motion};

use crate::KinematicsError;

/// One movable joint as the solver sees it.
#[derive(Debug, Clone)]
pub(crate) struct Seg {
    pub origin: Isometry3<f64>,
    pub axis: Unit<Vector3<f64>>,
    pub prismatic: bool,
    /// Position limits used by the solver (continuous joints: +-infinity).
    pub lower: f64,
    pub upper: f64,
}

/// Forward kinematics and Jacobians of one serial chain (an arm), with its joint limits.
#[derive(Debug, Clone)]
pub struct ArmKinematics {
    name: String,
    base_link: String,
    tip_link: String,
    joint_names: Vec<String>,
    limits: Vec<JointLimit>,
    pub(crate) segs: Vec<Seg>,
    tip_offset: Isometry3<f64>,
}

/// Frames of every joint for one configuration: what a Jacobian needs.
pub(crate) struct Frames {
    /// Joint axis in the base frame, per joint.
    pub axes: Vec<Vector3<f64>>,
    /// Joint origin in the base frame, per joint.
    pub points: Vec<Point3<f64>>,
    pub tip: Isometry3<f64>,
}

impl Frames {
    pub fn new(n: usize) -> Frames {
        Frames {
            axes: vec![Vector3::zeros(); n],
            points: vec![Point3::origin(); n],
            tip: Isometry3::identity(),
        }
    }
}

impl ArmKinematics {
    pub fn from_chain(chain: &Chain) -> Result<ArmKinematics, KinematicsError> {
        if chain.segments.is_empty() {
            return Err(KinematicsError::NoJoints {
                chain: chain.name.clone(),
            });
        }
        let segs = chain
            .segments
            .iter()
            .map(|s| Seg {
                origin: s.origin,
                axis: s.axis,
                prismatic: s.motion == Motion::Prismatic,
                lower: s.limit.lower,
                upper: s.limit.upper,
            })
            .collect();
        Ok(ArmKinematics {
            name: chain.name.clone(),
            base_link: chain.base_link.clone(),
            tip_link: chain.tip_link.clone(),
            joint_names: chain.joint_names(),
            limits: chain.limits(),
            segs,
            tip_offset: chain.tip_offset,
        })
    }

    /// The arm named `chain` (its tip link, e.g. "left_gripper") of `model`.
    pub fn from_model(
        model: &teamtree_urdf::RobotModel,
        chain: &str,
    ) -> Result<ArmKinematics, KinematicsError> {
        ArmKinematics::from_chain(&model.arm(chain)?)
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn base_link(&self) -> &str {
        &self.base_link
    }
    pub fn tip_link(&self) -> &str {
        &self.tip_link
    }
    pub fn dof(&self) -> usize {
        self.segs.len()
    }
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    pub fn limits(&self) -> &[JointLimit] {
        &self.limits
    }

    /// Middle of each joint's range (0 for continuous joints).
    pub fn mid_limits(&self) -> Vec<f64> {
        self.segs
            .iter()
            .map(|s| {
                if s.lower.is_finite() && s.upper.is_finite() {
                    0.5 * (s.lower + s.upper)
                } else {
                    0.0
                }
            })
            .collect()
    }

    pub(crate) fn check_len(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::WrongJointCount {
                chain: self.name.clone(),
                expected: self.dof(),
                got: q.len(),
            });
        }
        Ok(())
    }

    /// True when every joint is within its limits (plus `tolerance`).
    pub fn within_limits(&self, q: &[f64], tolerance: f64) -> bool {
        q.len() == self.dof()
            && self
                .segs
                .iter()
                .zip(q)
                .all(|(s, v)| *v >= s.lower - tolerance && *v <= s.upper + tolerance)
    }

    /// The first joint outside its limits, as (index, value).
    pub fn first_violation(&self, q: &[f64], tolerance: f64) -> Option<(usize, f64)> {
        self.segs
            .iter()
            .zip(q)
            .enumerate()
            .find(|(_, (s, v))| **v < s.lower - tolerance || **v > s.upper + tolerance)
            .map(|(i, (_, v))| (i, *v))
    }

    #[inline]
    fn motion(s: &Seg, q: f64) -> Isometry3<f64> {
        if s.prismatic {
            Isometry3::from_parts(
                Translation3::from(s.axis.into_inner() * q),
                UnitQuaternion::identity(),
            )
        } else {
            Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&s.axis, q),
            )
        }
    }

    /// Pose of the tip link in the base link frame. `q` must have `dof()` entries.
    pub fn fk(&self, q: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
        self.check_len(q)?;
        Ok(self.fk_unchecked(q))
    }

    pub(crate) fn fk_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (s, v) in self.segs.iter().zip(q) {
            t = t * s.origin * Self::motion(s, *v);
        }
        t * self.tip_offset
    }

    /// Pose of the frame of joint `index` (after its own motion) in the base frame.
    pub fn joint_frame(&self, q: &[f64], index: usize) -> Result<Isometry3<f64>, KinematicsError> {
        self.check_len(q)?;
        let mut t = Isometry3::identity();
        for (s, v) in self.segs.iter().zip(q).take(index + 1) {
            t = t * s.origin * Self::motion(s, *v);
        }
        Ok(t)
    }

    pub(crate) fn frames(&self, q: &[f64], out: &mut Frames) {
        let mut t = Isometry3::identity();
        for (i, (s, v)) in self.segs.iter().zip(q).enumerate() {
            t *= s.origin;
            out.axes[i] = t.rotation * s.axis.into_inner();
            out.points[i] = Point3::from(t.translation.vector);
            t *= Self::motion(s, *v);
        }
        out.tip = t * self.tip_offset;
    }

    /// Geometric Jacobian (6 x dof, rows: linear velocity then angular velocity of the tip, in the
    /// base frame), column-major: `jac[6 * j + r]`.
    pub(crate) fn jacobian_into(&self, f: &Frames, jac: &mut [f64]) {
        let p = f.tip.translation.vector;
        for (j, s) in self.segs.iter().enumerate() {
            let z = f.axes[j];
            let col = &mut jac[6 * j..6 * j + 6];
            if s.prismatic {
                col[..3].copy_from_slice(z.as_slice());
                col[3..].fill(0.0);
            } else {
                let v = z.cross(&(p - f.points[j].coords));
                col[..3].copy_from_slice(v.as_slice());
                col[3..].copy_from_slice(z.as_slice());
            }
        }
    }

    /// The 6 x dof geometric Jacobian at `q` as a matrix.
    pub fn jacobian(&self, q: &[f64]) -> Result<nalgebra::Matrix6xX<f64>, KinematicsError> {
        self.check_len(q)?;
        let mut f = Frames::new(self.dof());
        self.frames(q, &mut f);
        let mut jac = vec![0.0; 6 * self.dof()];
        self.jacobian_into(&f, &mut jac);
        Ok(nalgebra::Matrix6xX::from_column_slice(&jac))
    }
}
