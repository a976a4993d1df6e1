//! The one joint-limit check: the safety wrapper, the drivers and trajectory timing all call
//! [`check_positions`] with the same tolerance, so a trajectory the planner accepts is one the
//! robot accepts.

use crate::{HalError, JointLimit};

/// Allowed overshoot of a position limit (rad or m), for round-off in planners.
pub const POSITION_TOLERANCE: f64 = 1e-6;

/// The first joint position of `points` outside `limits` (by column: `limits[c]` bounds
/// column `c`) by more than [`POSITION_TOLERANCE`], as [`HalError::LimitExceeded`] naming the
/// joint and the point.
pub fn check_positions<'a, P>(limits: &[&JointLimit], points: P) -> Result<(), HalError>
where
    P: IntoIterator<Item = &'a [f64]>,
{
    for (i, q) in points.into_iter().enumerate() {
        for (v, l) in q.iter().zip(limits) {
            if !l.contains(*v, POSITION_TOLERANCE) {
                return Err(HalError::LimitExceeded {
                    joint: l.name.clone(),
                    point: i,
                    value: *v,
                    min: l.lower,
                    max: l.upper,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_first_joint_and_point_outside() {
        let a = JointLimit {
            name: "a".into(),
            lower: -1.0,
            upper: 1.0,
            velocity: 1.0,
            effort: 0.0,
        };
        let pts: [&[f64]; 2] = [&[0.0], &[1.5]];
        let e = check_positions(&[&a], pts).err();
        assert!(
            matches!(e, Some(HalError::LimitExceeded { ref joint, point: 1, .. }) if joint == "a")
        );
        let ok: [&[f64]; 1] = [&[1.0 + POSITION_TOLERANCE / 2.0]];
        assert!(check_positions(&[&a], ok).is_ok());
    }
}
