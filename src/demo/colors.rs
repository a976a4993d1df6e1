//! Object colors by name: what the MuJoCo twin paints an object, and the HSV range the robot's
//! color-blob tracker looks for (seed 6.3.1: "each with a different color ... by tracking each
//! color, the system knows when one object is moved").

use teamtree_perception::BlobSpec;

/// A color the twin can paint and the tracker can find: RGBA for MuJoCo, and OpenCV's HSV
/// (hue 0..=179).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paint {
    pub name: &'static str,
    pub rgba: [f64; 4],
}

/// The colors objects may have when the robot watches through the rendered camera. Red is
/// missing on purpose (the twin's Baxter is red), and so are the table's and the hand's browns.
pub const PALETTE: [Paint; 7] = [
    Paint {
        name: "blue",
        rgba: [0.10, 0.25, 0.95, 1.0],
    },
    Paint {
        name: "green",
        rgba: [0.10, 0.75, 0.20, 1.0],
    },
    Paint {
        name: "yellow",
        rgba: [0.90, 0.90, 0.10, 1.0],
    },
    Paint {
        name: "pink",
        rgba: [1.00, 0.40, 0.75, 1.0],
    },
    Paint {
        name: "orange",
        rgba: [1.00, 0.35, 0.00, 1.0],
    },
    Paint {
        name: "purple",
        rgba: [0.55, 0.15, 0.85, 1.0],
    },
    Paint {
        name: "cyan",
        rgba: [0.05, 0.85, 0.90, 1.0],
    },
];

/// The palette entry for a color name (case-insensitive).
pub fn paint(name: &str) -> Option<Paint> {
    PALETTE
        .iter()
        .copied()
        .find(|p| p.name.eq_ignore_ascii_case(name.trim()))
}

/// The names of the palette, for error messages.
pub fn palette_names() -> Vec<&'static str> {
    PALETTE.iter().map(|p| p.name).collect()
}

/// OpenCV HSV of an RGBA color: hue 0..=179, saturation and value 0..=255.
pub fn hsv_of(rgba: [f64; 4]) -> [f64; 3] {
    teamtree_perception::hsv_of([rgba[0], rgba[1], rgba[2]])
}

/// The tracker's spec for an object painted `paint` ([`BlobSpec::for_color`]; every palette
/// colour is saturated, so only a colour from elsewhere gives `None`).
pub fn blob_spec(object: &str, paint: Paint, min_area_px: f64) -> Option<BlobSpec> {
    let [r, g, b, _] = paint.rgba;
    BlobSpec::for_color(object, [r, g, b], min_area_px)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hues_follow_opencv_and_ranges_wrap() {
        let hsv = hsv_of([1.0, 0.5, 0.0, 1.0]);
        assert!((hsv_of(paint("orange").expect("orange").rgba)[0] - 10.5).abs() < 1e-9);
        assert!((hsv[0] - 15.0).abs() < 1e-9 && (hsv[1] - 255.0).abs() < 1e-9);
        assert!((hsv_of([0.0, 0.0, 1.0, 1.0])[0] - 120.0).abs() < 1e-9);
        // Pink's hue (about 162) stays clear of red (0/179): no wrap.
        let pink = blob_spec("p", paint("Pink").expect("pink"), 10.0).expect("saturated");
        assert!(pink.hsv_low[0] < pink.hsv_high[0], "{pink:?}");
        assert!(pink.hsv_high[0] < 175, "{pink:?}");
        // A hue near 0 wraps: low above high.
        let red = blob_spec(
            "r",
            Paint {
                name: "red",
                rgba: [1.0, 0.0, 0.05, 1.0],
            },
            10.0,
        )
        .expect("saturated");
        assert!(red.hsv_low[0] > red.hsv_high[0], "{red:?}");
        assert_eq!(paint("grey"), None);
    }

    #[test]
    fn no_two_colors_share_a_hue() {
        let hues: Vec<(u8, u8)> = PALETTE
            .iter()
            .map(|p| {
                let b = blob_spec(p.name, *p, 10.0).expect("saturated");
                (b.hsv_low[0], b.hsv_high[0])
            })
            .collect();
        for (i, a) in hues.iter().enumerate() {
            for (j, b) in hues.iter().enumerate().skip(i + 1) {
                // No wrapping range in the palette, so plain intervals.
                assert!(a.0 <= a.1 && b.0 <= b.1);
                assert!(
                    a.1 < b.0 || b.1 < a.0,
                    "{} {a:?} and {} {b:?} overlap",
                    PALETTE[i].name,
                    PALETTE[j].name
                );
            }
        }
    }

    #[test]
    fn the_palette_is_told_apart_from_table_hand_and_robot() {
        // The table top, the hand and Baxter's links must fall outside every object's range.
        let others = [
            [0.6, 0.45, 0.3, 1.0],
            teamtree_mujoco::mjcf::SKIN_RGBA,
            [0.55, 0.12, 0.12, 1.0],
        ];
        for p in PALETTE {
            let spec = blob_spec(p.name, p, 10.0).expect("saturated");
            for o in others {
                let [h, s, v] = hsv_of(o);
                let hue_in = if spec.hsv_low[0] <= spec.hsv_high[0] {
                    h >= spec.hsv_low[0] as f64 && h <= spec.hsv_high[0] as f64
                } else {
                    h >= spec.hsv_low[0] as f64 || h <= spec.hsv_high[0] as f64
                };
                let inside = hue_in && s >= spec.hsv_low[1] as f64 && v >= spec.hsv_low[2] as f64;
                assert!(!inside, "{} would see {o:?}", p.name);
            }
        }
    }
}
