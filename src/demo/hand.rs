//! The teacher's hand moving one part the way a person does: reach for it, take it, lift it
//! clear of the other parts, carry it over its target, lower it there, let go, and go back to
//! rest. (`teamtree_sim::HandTask` carries in a straight line at table height, which on the
//! physics twin sweeps the carried part through the others.)

use teamtree_sim::{Point, Twin, TwinError};

/// A hand is at a waypoint within this distance, metres (the twins put the hand exactly on its
/// target on the step that reaches it).
const ARRIVED: f64 = 1e-6;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CarryPhase {
    Reaching,
    Lifting,
    Crossing,
    Lowering,
    Returning,
    Done,
}

/// One part moved by one hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Carry {
    pub hand: String,
    pub object: String,
    pub target: Point,
    pub speed: f64,
    pub rest: Point,
    /// Height of the carry above the table, metres.
    pub lift: f64,
    phase: CarryPhase,
    placed: bool,
}

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Carry {
    /// Start reaching for `object`.
    pub fn start(
        twin: &dyn Twin,
        hand: &str,
        object: &str,
        target: Point,
        speed: f64,
        rest: Point,
        lift: f64,
    ) -> Result<Carry, TwinError> {
        let at = twin.object(object)?;
        twin.set_hand_target(hand, at, speed)?;
        Ok(Carry {
            hand: hand.into(),
            object: object.into(),
            target,
            speed,
            rest,
            lift: lift.max(target[2]).max(at[2]),
            phase: CarryPhase::Reaching,
            placed: false,
        })
    }

    pub fn phase(&self) -> CarryPhase {
        self.phase
    }

    /// The part has been let go at its target.
    pub fn placed(&self) -> bool {
        self.placed
    }

    /// Advance after the twin stepped.
    pub fn update(&mut self, twin: &dyn Twin) -> Result<CarryPhase, TwinError> {
        let h = twin.hand(&self.hand)?;
        let at = |p: Point| dist(h.position, p) <= ARRIVED;
        let next = match self.phase {
            CarryPhase::Reaching => {
                let obj = twin.object(&self.object)?;
                if at(obj) {
                    twin.attach(&self.hand, &self.object)?;
                    Some((CarryPhase::Lifting, [obj[0], obj[1], self.lift]))
                } else {
                    if dist(h.target, obj) > ARRIVED {
                        // The part moved (physics): follow it.
                        twin.set_hand_target(&self.hand, obj, self.speed)?;
                    }
                    None
                }
            }
            CarryPhase::Lifting if at(h.target) => Some((
                CarryPhase::Crossing,
                [self.target[0], self.target[1], self.lift],
            )),
            CarryPhase::Crossing if at(h.target) => Some((CarryPhase::Lowering, self.target)),
            CarryPhase::Lowering if at(h.target) => {
                twin.detach(&self.hand)?;
                self.placed = true;
                Some((CarryPhase::Returning, self.rest))
            }
            CarryPhase::Returning if at(self.rest) => {
                self.phase = CarryPhase::Done;
                None
            }
            _ => None,
        };
        if let Some((phase, p)) = next {
            twin.set_hand_target(&self.hand, p, self.speed)?;
            self.phase = phase;
        }
        Ok(self.phase)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;
    use teamtree_sim::{KinematicTwin, ObjectSpec, TwinConfig};

    #[test]
    fn the_part_goes_up_over_and_down_onto_its_target() {
        let twin = KinematicTwin::baxter(TwinConfig {
            objects: vec![ObjectSpec {
                name: "leg".into(),
                position: [0.0, 0.3, 0.04],
            }],
            ..TwinConfig::default()
        })
        .expect("twin");
        let rest = [0.45, 0.0, 0.10];
        twin.add_hand("h", rest).expect("hand");
        let target = [-0.1, 0.0, 0.04];
        let mut c = Carry::start(&twin, "h", "leg", target, 0.5, rest, 0.16).expect("start");
        let mut phases = vec![c.phase()];
        let mut highest: f64 = 0.0;
        for _ in 0..1000 {
            twin.step(Duration::from_millis(10)).expect("step");
            let p = c.update(&twin).expect("update");
            highest = highest.max(twin.object("leg").expect("leg")[2]);
            if phases.last() != Some(&p) {
                phases.push(p);
            }
        }
        use CarryPhase::*;
        assert_eq!(
            phases,
            vec![Reaching, Lifting, Crossing, Lowering, Returning, Done]
        );
        assert!(c.placed());
        assert!(dist(twin.object("leg").expect("leg"), target) < 1e-6);
        assert!((highest - 0.16).abs() < 1e-6, "{highest}");
        assert_eq!(twin.hand("h").expect("hand").carrying, None);
    }
}
