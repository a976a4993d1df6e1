//! The table frame from points a person shows: they guide the arm (Baxter's arms go limp in
//! zero-g while a cuff is held) until the fingertips rest on a mark and say "here"; the
//! fingertip's position then (forward kinematics of the measured joints) is a point of the
//! table. The first point becomes the table frame's origin, the x axis points toward the second
//! (as `fit_table` does with measured points).

use std::time::{Duration, Instant};

use teamtree_hal::Speech;
use teamtree_kinematics::calibrate::TableObservations;
use teamtree_kinematics::nalgebra::Point3;

use crate::motion::ArmMover;
use crate::CalibrationError;

/// What counts as the person's word that the fingertips are on a mark.
pub fn is_here(text: &str) -> bool {
    text.split(|c: char| !c.is_alphanumeric())
        .any(|w| w.eq_ignore_ascii_case("here"))
}

/// How many points to ask for and how.
#[derive(Debug, Clone, Copy)]
pub struct GuidedPlan {
    pub points: usize,
    /// How far the fingertips reach past the tip link along its approach axis (m).
    pub tip_offset: f64,
    /// How long to wait for each "here".
    pub timeout: Duration,
}

impl GuidedPlan {
    /// `points` points, Baxter's long fingers, three minutes each.
    pub fn new(points: usize) -> GuidedPlan {
        GuidedPlan {
            points,
            tip_offset: crate::touch::FINGERTIP_OFFSET,
            timeout: Duration::from_secs(180),
        }
    }
}

/// Ask for `plan.points` points through `speech`; the observations of table `frame` in `parent`
/// (the arm's base).
pub fn guided_table(
    mover: &ArmMover,
    speech: &dyn Speech,
    plan: &GuidedPlan,
    frame: &str,
    parent: &str,
    mut progress: impl FnMut(usize, [f64; 3]),
) -> Result<TableObservations, CalibrationError> {
    let GuidedPlan {
        points,
        tip_offset,
        timeout,
    } = *plan;
    if points < 3 {
        return Err(CalibrationError::TooFew {
            what: "points to show".into(),
            got: points,
            needed: 3,
            hint: "ask for three or more, the first the table origin, the second on its x axis"
                .into(),
        });
    }
    let mut got = Vec::with_capacity(points);
    for i in 0..points {
        let which = match i {
            0 => " (the table origin)".to_string(),
            1 => " (along the table's x axis, far from the first)".to_string(),
            _ => String::new(),
        };
        speech.say(&format!(
            "Guide my fingertips onto point {} of {points}{which} and say here.",
            i + 1
        ))?;
        let asked = Instant::now();
        loop {
            let left = timeout.saturating_sub(asked.elapsed());
            if left.is_zero() {
                return Err(CalibrationError::TooFew {
                    what: "points shown".into(),
                    got: i,
                    needed: points,
                    hint: format!(
                        "nobody said \"here\" within {:.0} s for point {}",
                        timeout.as_secs_f64(),
                        i + 1
                    ),
                });
            }
            let Some(u) = speech.listen(left.min(Duration::from_millis(500)))? else {
                continue;
            };
            if is_here(&u.text) {
                break;
            }
        }
        let tip = mover.tip()? * Point3::new(0.0, 0.0, tip_offset);
        let p = [tip.x, tip.y, tip.z];
        progress(i, p);
        speech.say(&format!("Point {} noted.", i + 1))?;
        got.push(p);
    }
    Ok(TableObservations {
        frame: frame.to_string(),
        parent: parent.to_string(),
        points: got,
        origin: None,
        x_toward: None,
    })
}

#[cfg(test)]
mod tests {
    use super::is_here;

    #[test]
    fn here_is_a_word_of_what_was_heard() {
        assert!(is_here("here"));
        assert!(is_here("Okay, HERE."));
        assert!(!is_here("there"));
        assert!(!is_here("where is it"));
    }
}
