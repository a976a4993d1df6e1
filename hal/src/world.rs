//! [`World`]: where named objects and people's hands are, in a named frame, with the time they
//! were observed. In the spirit of OpenRR arci's `TransformResolver`: the executor and the
//! intent tracker read the world only through it, whether the answer comes from a simulator's
//! truth, from cameras through calibrated frames, or from a file describing a fixed workcell.

use serde::{Deserialize, Serialize};

use crate::{HalError, Point, Pose, Time};

/// One thing seen: an object or a hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observed {
    pub name: String,
    /// The frame `position` is given in (the world's [`World::frame`]).
    pub frame: String,
    pub position: Point,
    /// When it was observed, on the clock of the run.
    pub stamp: Time,
}

/// Where things are. Positions are in [`World::frame`]; [`World::base_from_world`] maps them
/// into the robot's base frame. Every method takes `&self` (a world is shared between the
/// executors of several arms and the intent tracker).
pub trait World: Send + Sync {
    /// The frame every position is given in, e.g. "table".
    fn frame(&self) -> &str;
    /// The pose of [`World::frame`] in the robot base frame.
    fn base_from_world(&self) -> Pose;
    /// Every object known now.
    fn objects(&self) -> Result<Vec<Observed>, HalError>;
    /// One object; [`HalError::Unknown`] naming the known ones if it is not there.
    fn object(&self, name: &str) -> Result<Observed, HalError> {
        let all = self.objects()?;
        let known = all
            .iter()
            .map(|o| o.name.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        all.iter()
            .find(|o| o.name == name)
            .cloned()
            .ok_or_else(|| HalError::Unknown {
                kind: format!("object in the {} world", self.frame()),
                name: name.to_string(),
                known,
            })
    }
    /// The objects that rest within `within` metres of their target now (`targets`: where each
    /// goes, in this world's frame): what the world shows done.
    fn at_targets(
        &self,
        targets: &std::collections::BTreeMap<String, Point>,
        within: f64,
    ) -> Result<Vec<String>, HalError> {
        Ok(self
            .objects()?
            .into_iter()
            .filter(|o| {
                targets
                    .get(&o.name)
                    .is_some_and(|t| crate::distance(o.position, *t) <= within)
            })
            .map(|o| o.name)
            .collect())
    }
    /// People's hands seen now (none where nothing watches people).
    fn hands(&self) -> Result<Vec<Observed>, HalError> {
        Ok(Vec::new())
    }
    /// The executor placed `object` at `at` (world frame). A world that observes (a
    /// simulator, a camera) ignores this: it will see the object. A static world has no other
    /// way to learn it, and believes it.
    fn placed(&self, _object: &str, _at: Point, _stamp: Time) -> Result<(), HalError> {
        Ok(())
    }
}
