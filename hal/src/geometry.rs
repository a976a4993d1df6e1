//! The few geometric types every layer shares: a point, a rigid pose, and which of a
//! two-armed robot's arms.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::HalError;

/// A point in some named frame, metres.
pub type Point = [f64; 3];

/// Distance between two points, metres.
pub fn distance(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// A rigid transform: rotate by the unit quaternion `rotation` (x, y, z, w), then translate.
/// `Pose` of frame B in frame A maps B coordinates to A coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub translation: Point,
    /// Unit quaternion x, y, z, w.
    pub rotation: [f64; 4],
}

impl Default for Pose {
    fn default() -> Self {
        Pose::IDENTITY
    }
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        translation: [0.0; 3],
        rotation: [0.0, 0.0, 0.0, 1.0],
    };

    /// A pure translation (the frames' axes parallel).
    pub fn translation(p: Point) -> Pose {
        Pose {
            translation: p,
            ..Pose::IDENTITY
        }
    }

    /// True when the rotation is the identity (to round-off).
    pub fn is_translation(&self) -> bool {
        let [x, y, z, _] = self.rotation;
        x.abs() < 1e-12 && y.abs() < 1e-12 && z.abs() < 1e-12
    }

    /// The inverse transform (parent frame into child frame).
    pub fn inverse(&self) -> Pose {
        let [x, y, z, w] = self.rotation;
        let conj = Pose {
            translation: [0.0; 3],
            rotation: [-x, -y, -z, w],
        };
        let t = conj.apply(self.translation);
        Pose {
            translation: [-t[0], -t[1], -t[2]],
            rotation: conj.rotation,
        }
    }

    /// `p` (in this pose's child frame) in the parent frame.
    pub fn apply(&self, p: Point) -> Point {
        let [x, y, z, w] = self.rotation;
        // v' = v + 2w (u x v) + 2 u x (u x v), u = (x, y, z)
        let u = [x, y, z];
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let c1 = cross(u, p);
        let c2 = cross(u, c1);
        [
            p[0] + 2.0 * w * c1[0] + 2.0 * c2[0] + self.translation[0],
            p[1] + 2.0 * w * c1[1] + 2.0 * c2[1] + self.translation[1],
            p[2] + 2.0 * w * c1[2] + 2.0 * c2[2] + self.translation[2],
        ]
    }
}

/// Which of a two-armed robot's arms (Baxter's limbs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    pub fn as_str(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// The URDF chain's tip link of this arm on Baxter.
    pub fn chain(self) -> &'static str {
        match self {
            Side::Left => "left_gripper",
            Side::Right => "right_gripper",
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Side {
    type Err = HalError;
    fn from_str(s: &str) -> Result<Side, HalError> {
        match s.to_ascii_lowercase().as_str() {
            "left" => Ok(Side::Left),
            "right" => Ok(Side::Right),
            _ => Err(HalError::Unknown {
                kind: "arm side".into(),
                name: s.to_string(),
                known: "left, right".into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turn_about_z_maps_x_to_y() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let p = Pose {
            translation: [1.0, 0.0, 0.0],
            rotation: [0.0, 0.0, h, h],
        };
        let q = p.apply([1.0, 0.0, 0.0]);
        assert!(distance(q, [1.0, 1.0, 0.0]) < 1e-12, "{q:?}");
        assert!(!p.is_translation());
        let back = p.inverse().apply(q);
        assert!(distance(back, [1.0, 0.0, 0.0]) < 1e-12, "{back:?}");
        assert!(Pose::translation([1.0, 2.0, 3.0]).is_translation());
    }

    #[test]
    fn sides_parse_in_any_case_and_name_the_bad_one() {
        assert_eq!("LEFT".parse::<Side>(), Ok(Side::Left));
        let e = "middle".parse::<Side>().err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("unknown arm side 'middle' (known: left, right)")
        );
    }
}
