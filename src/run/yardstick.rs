//! The yardstick of a scenario: the shortest makespan its agents could reach together
//! (`teamtree_runtime::schedule::best` on the durations of `timing.rs`), to measure the team
//! against. Robots' durations are planned from where the arms start (later plans in a run start
//! from the last retreat, often shorter: for robots it is a close, not a strict, bound);
//! people's follow their policy's pace, reaching from where the hand is when they choose (on
//! its way back to rest from their last object, as far as it went during the pause), with the
//! MuJoCo hand's carry lift on that backend.

use std::collections::BTreeMap;
use std::sync::Arc;

use teamtree_runtime::schedule::{best, Problem, Schedule, WorkerStart};
use teamtree_sim::TwinWorld;
use teamtree_tree::NodeId;

use super::backend::{arm_executor, kinematic_twin};
use super::error::RunError;
use super::scenario::Scenario;
use super::timing::{person_duration_of, person_home, robot_durations};

/// The best schedule and who its workers are (robots first, then people, as in the scenario).
pub struct Yardstick {
    pub schedule: Schedule,
    pub workers: Vec<String>,
}

/// The best makespan of `s`'s tree over its robots and people.
pub fn yardstick(s: &Scenario) -> Result<Yardstick, RunError> {
    let twin = Arc::new(kinematic_twin(s)?);
    let world = Arc::new(TwinWorld::new(twin.clone()));
    let mut robots: Vec<BTreeMap<NodeId, Option<f64>>> = Vec::new();
    let mut workers = Vec::new();
    for (name, side) in &s.sides {
        let exec = arm_executor(name, *side, twin.as_ref(), world.clone(), s)?;
        robots.push(robot_durations(&s.tree, &exec).into_iter().collect());
        workers.push(name.clone());
    }
    let humans = &s.file.agents.humans;
    workers.extend(humans.iter().map(|h| h.name.clone()));
    let durations = |w: usize, n: NodeId, after: Option<NodeId>| -> Option<f64> {
        match robots.get(w) {
            Some(r) => r.get(&n).copied().flatten(),
            None => humans
                .get(w - robots.len())
                .and_then(|h| person_duration_of(s, h, n, after)),
        }
    };
    let schedule = best(&Problem {
        tree: &s.tree,
        done: &|_| false,
        choice: &|_| None,
        workers: (0..workers.len())
            .map(|w| {
                let person = w.checked_sub(robots.len()).and_then(|h| humans.get(h));
                WorkerStart {
                    free_at: person.map_or(0.0, |h| h.start_after),
                    after: None,
                    home_after: person.map(|h| person_home(s, h)),
                }
            })
            .collect(),
        under_way: Vec::new(),
        durations: &durations,
    })
    .map_err(|e| RunError::Scenario {
        source_name: s.source.clone(),
        field: "tree".into(),
        reason: format!("no yardstick: {e}"),
    })?;
    Ok(Yardstick { schedule, workers })
}
