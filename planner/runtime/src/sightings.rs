//! [`Sightings`]: when what the world shows becomes what the team knows.
//!
//! The done set only grows: once a behavior is done in a published state, every peer builds on
//! it (its successors become eligible) and no message can take it back; that is what keeps the
//! claim protocol's argument simple (PROTOCOL.md). A camera, though, can be wrong for a frame: an
//! object carried across its target, a blob of the wrong colour, a hand's shadow. So a done that
//! comes from perception (an object seen at its target, not an executor's report) is held back
//! first:
//!
//! - **The rule.** A behavior the world shows done is *sighted*; it becomes done (the agent's
//!   `observe_done`, then published) only once the world has shown it done on every pass for
//!   [`SETTLE`]. A pass in that time that shows it not done (the object seen off its target, or
//!   not at all) *withdraws* the sighting; the next sighting starts the wait again. Nothing of a
//!   withdrawn sighting reached the team, so nobody built on it.
//! - **After.** Once done, it stays done. An object that leaves its target later is not undone:
//!   it is a fault of the behavior that was built on (the robot's Positioning check, or the
//!   seed's dialogue), not a change of the task's history.
//!
//! The cost is [`SETTLE`] of latency on what the world shows (executors' own reports are not
//! delayed). Used by [`crate::Member::observe`] (a robot's or a witness's view of the world) and
//! by the person watcher of `teamtree-intent` (a person's placement seen through a camera).

use std::collections::BTreeMap;
use std::time::Duration;

use teamtree_hal::Time;
use teamtree_tree::NodeId;

/// How long the world must show a behavior done, without a break, before it counts.
pub const SETTLE: Duration = Duration::from_millis(500);

/// What one pass of [`Sightings::update`] decided.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Settled {
    /// Seen done for [`SETTLE`]: done now.
    pub confirmed: Vec<NodeId>,
    /// Seen done a moment, then not: never reached the team.
    pub withdrawn: Vec<NodeId>,
}

/// Behaviors the world shows done, and since when, until they are confirmed or withdrawn.
#[derive(Debug, Clone)]
pub struct Sightings {
    settle: Duration,
    since: BTreeMap<NodeId, Time>,
}

impl Default for Sightings {
    fn default() -> Self {
        Sightings::new(SETTLE)
    }
}

impl Sightings {
    pub fn new(settle: Duration) -> Sightings {
        Sightings {
            settle,
            since: BTreeMap::new(),
        }
    }

    /// This pass's view: `seen`, every behavior the world shows done now. Each is confirmed
    /// (once, and then forgotten here) when it has been seen on every pass for the settle time.
    pub fn update(&mut self, seen: &[NodeId], now: Time) -> Settled {
        let mut out = Settled::default();
        self.since.retain(|n, _| {
            let kept = seen.contains(n);
            if !kept {
                out.withdrawn.push(*n);
            }
            kept
        });
        for n in seen {
            let since = *self.since.entry(*n).or_insert(now);
            if now.saturating_sub(since) >= self.settle {
                self.since.remove(n);
                out.confirmed.push(*n);
            }
        }
        out
    }

    /// Start the wait for `node` now (unless it is waiting already).
    pub fn sight(&mut self, node: NodeId, now: Time) {
        self.since.entry(node).or_insert(now);
    }

    /// Whether `node` is sighted and waiting to be confirmed.
    pub fn sighted(&self, node: NodeId) -> bool {
        self.since.contains_key(&node)
    }

    /// Every behavior sighted and waiting.
    pub fn waiting(&self) -> impl Iterator<Item = NodeId> + '_ {
        self.since.keys().copied()
    }

    /// Forget `node` (it became done another way: its executor, a peer).
    pub fn forget(&mut self, node: NodeId) {
        self.since.remove(&node);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(ms: u64) -> Time {
        Time::from_millis(ms)
    }

    #[test]
    fn a_behavior_seen_done_throughout_the_settle_time_is_confirmed_once() {
        let mut s = Sightings::default();
        let cup = NodeId(1);
        for ms in (0..500).step_by(100) {
            assert_eq!(s.update(&[cup], at(ms)), Settled::default(), "{ms} ms");
            assert!(s.sighted(cup));
        }
        assert_eq!(s.update(&[cup], at(500)).confirmed, [cup]);
        assert!(!s.sighted(cup));
    }

    #[test]
    fn one_pass_off_target_withdraws_the_sighting_and_the_wait_starts_again() {
        let mut s = Sightings::default();
        let (cup, tea) = (NodeId(1), NodeId(2));
        s.update(&[cup, tea], at(0));
        s.update(&[cup, tea], at(300));
        // The cup is seen off its target for one frame: a carry across it, not a placement.
        assert_eq!(
            s.update(&[tea], at(400)),
            Settled {
                confirmed: vec![],
                withdrawn: vec![cup]
            }
        );
        assert_eq!(s.update(&[cup, tea], at(500)).confirmed, [tea]);
        // The cup's wait began again at 500 ms.
        assert_eq!(s.update(&[cup], at(900)), Settled::default());
        assert_eq!(s.update(&[cup], at(1000)).confirmed, [cup]);
    }
}
