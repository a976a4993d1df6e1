//! What a run produced, and the summary printed after it.

use std::fmt::Write;

use serde::Serialize;
use teamtree_runtime::AgentTimeline;
use teamtree_sim::Point;

/// One progress line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Line {
    /// Simulated seconds.
    pub at: f64,
    pub agent: String,
    pub text: String,
}

impl std::fmt::Display for Line {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:8.2}s  {:<8} {}", self.at, self.agent, self.text)
    }
}

/// How one agent's go at one behavior ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExecOutcome {
    Placed,
    /// The robot yielded to a person in a dialogue.
    Yielded,
    /// The person moved on (told by the robot, or it was done already).
    GaveUp,
    /// A fault: unreachable, missed grasp, object not at the target.
    Failed,
    Killed,
    /// A person's errand for a fault dialogue (put back, hand over, help place).
    Helped,
    Unfinished,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Execution {
    pub agent: String,
    pub object: String,
    pub start: f64,
    pub end: f64,
    pub outcome: ExecOutcome,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CollisionReport {
    pub at: f64,
    pub robot: String,
    pub human: String,
    pub object: String,
    /// `robot-continues` ("Yes") or `human-continues` ("No").
    pub resolution: String,
}

/// One dialogue turn (collision or fault), as recorded and published.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Turn {
    pub at: f64,
    /// "collision" or "fault".
    pub topic: String,
    pub speaker: String,
    pub text: String,
    pub object: String,
    /// On the last turn of a dialogue: how it ended.
    pub resolution: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultReport {
    pub at: f64,
    pub agent: String,
    pub what: String,
    /// How its dialogue ended (seed 3.3: human_finish, robot_finish, collab_finish,
    /// robot_retry), or how it was settled without one.
    pub resolution: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentReport {
    pub name: String,
    /// `robot` or `human`.
    pub kind: String,
    /// Behaviors this agent completed.
    pub done: Vec<String>,
    pub busy_s: f64,
    pub idle_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectReport {
    pub name: String,
    pub position: Point,
    pub target: Point,
    /// Distance from the target, metres.
    pub error_m: f64,
    /// Distance from where it started, metres (an OR alternative nobody chose stays put).
    pub moved_m: f64,
}

/// Everything a run produced.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub name: String,
    pub seed: u64,
    pub completed: bool,
    /// Simulated seconds until the task was done (or the run gave up).
    pub time_s: f64,
    pub ticks: u64,
    pub lines: Vec<Line>,
    pub executions: Vec<Execution>,
    pub agents: Vec<AgentReport>,
    pub collisions: Vec<CollisionReport>,
    pub faults: Vec<FaultReport>,
    /// Every dialogue turn, in order.
    pub dialogue: Vec<Turn>,
    pub objects: Vec<ObjectReport>,
    /// `camera: render`: per person, frames the camera looked at and frames with the hand found.
    pub sightings: Vec<Sighting>,
    #[serde(skip)]
    pub timelines: Vec<AgentTimeline>,
}

/// How often the camera found a person's hand.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sighting {
    pub person: String,
    pub frames: u64,
    pub found: u64,
}

impl RunReport {
    /// The summary after the progress lines.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} {} in {:.2} s simulated (seed {}): {} collision(s), {} fault(s)",
            self.name,
            if self.completed { "done" } else { "NOT done" },
            self.time_s,
            self.seed,
            self.collisions.len(),
            self.faults.len()
        );
        let _ = writeln!(
            s,
            "{:<10} {:<6} {:>9} {:>8} {:>8}  sub-tasks",
            "agent", "kind", "done", "busy s", "idle s"
        );
        for a in &self.agents {
            let _ = writeln!(
                s,
                "{:<10} {:<6} {:>9} {:>8.2} {:>8.2}  {}",
                a.name,
                a.kind,
                a.done.len(),
                a.busy_s,
                a.idle_s,
                a.done.join(", ")
            );
        }
        for c in &self.collisions {
            let _ = writeln!(
                s,
                "collision {:.2}s {} / {} on the {}: {}",
                c.at, c.robot, c.human, c.object, c.resolution
            );
        }
        for f in &self.faults {
            let _ = writeln!(
                s,
                "fault     {:.2}s {}: {}{}",
                f.at,
                f.agent,
                f.what,
                f.resolution
                    .as_ref()
                    .map(|r| format!(" -> {r}"))
                    .unwrap_or_default()
            );
        }
        let placed = |o: &&ObjectReport| o.error_m <= teamtree_executor::PLACED_WITHIN;
        // Not placed and within 2 cm of its start: left alone (an OR alternative nobody chose).
        let untouched =
            |o: &&ObjectReport| !placed(o) && o.moved_m <= teamtree_executor::PLACED_WITHIN;
        let worst = self
            .objects
            .iter()
            .filter(|o| !untouched(o))
            .map(|o| o.error_m)
            .fold(0.0_f64, f64::max);
        let left: Vec<&str> = self
            .objects
            .iter()
            .filter(untouched)
            .map(|o| o.name.as_str())
            .collect();
        let _ = writeln!(
            s,
            "objects: {} placed, worst {:.1} mm from its target{}",
            self.objects.iter().filter(placed).count(),
            worst * 1e3,
            if left.is_empty() {
                String::new()
            } else {
                format!("; left where they started: {}", left.join(", "))
            }
        );
        s
    }
}
