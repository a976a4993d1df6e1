//! `teamtree study`: a study's robot steps on the twin or a robot. [`TwinConductor`] says a
//! condition's speech through a HAL [`Speech`] device and runs its task as `teamtree run`
//! does (the condition's scenario with its settings, on the MuJoCo twin by default), and
//! turns the run's report into what the study stores.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use teamtree_hal::Speech;
use teamtree_study::protocol::Condition;
use teamtree_study::session::Conductor;
use teamtree_study::store::{Participant, RunRecord};
use teamtree_study::StudyError;

use crate::run::{run_scenario, Backend, Quiet, RunReport, Scenario};

/// A study's robots: one speech device and the twin.
pub struct TwinConductor {
    speech: Arc<dyn Speech>,
    /// Where the study file is (its scenarios are named relative to it).
    dir: PathBuf,
    /// `--backend`: the scenario's own when None.
    backend: Option<Backend>,
    /// Run seeds are `seed + 1000 * position + trial`.
    seed: u64,
    /// Said before each speech (e.g. "[Blue NAO] speaks"), for the experimenter.
    announce: Box<dyn Fn(&str) + Send>,
}

impl TwinConductor {
    pub fn new(
        speech: Arc<dyn Speech>,
        study_file: &Path,
        backend: Option<Backend>,
        seed: u64,
        announce: Box<dyn Fn(&str) + Send>,
    ) -> TwinConductor {
        TwinConductor {
            speech,
            dir: study_file
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default(),
            backend,
            seed,
            announce,
        }
    }

    /// The condition's scenario with its settings (`set`) and the backend chosen here.
    pub fn scenario(&self, c: &Condition) -> Result<Scenario, StudyError> {
        let Some(name) = &c.scenario else {
            return Err(robot(format!("condition {} has no scenario", c.id), None));
        };
        let path = self.dir.join(name);
        let text = std::fs::read_to_string(&path).map_err(|source| StudyError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let source = format!("{} (condition {})", path.display(), c.id);
        let mut set = c.set.clone();
        if let Some(b) = self.backend {
            set.insert(
                "backend".into(),
                serde_json::to_value(b).unwrap_or_default(),
            );
        }
        Scenario::parse(&with_fields(&text, &set), &source)
            .map_err(|e| robot(source.clone(), Some(Box::new(e))))
    }
}

/// A scenario's YAML with top-level fields replaced: each field's own lines (the key at
/// column 0 and what is indented under it) are dropped, and `key: VALUE` (JSON, which is
/// YAML) is appended. The text is edited, not re-serialised, so the file's own YAML (e.g.
/// `yes` and `no` answers) reads as it always does.
pub fn with_fields(
    text: &str,
    set: &std::collections::BTreeMap<String, serde_json::Value>,
) -> String {
    let mut out = String::new();
    let mut skipping = false;
    for line in text.lines() {
        let top = !line.starts_with([' ', '\t', '#']) && !line.trim().is_empty();
        if top {
            skipping = set.keys().any(|k| {
                line.strip_prefix(k.as_str())
                    .is_some_and(|r| r.starts_with(':'))
            });
        }
        if !skipping {
            out.push_str(line);
            out.push('\n');
        }
    }
    for (k, v) in set {
        out.push_str(&format!("{k}: {v}\n"));
    }
    out
}

fn robot(what: String, source: Option<Box<dyn std::error::Error + Send + Sync>>) -> StudyError {
    StudyError::Robot { what, source }
}

impl Conductor for TwinConductor {
    fn say(&mut self, robot_name: &str, text: &str) -> Result<(), StudyError> {
        (self.announce)(&format!("{robot_name} speaks"));
        self.speech
            .say(text)
            .map_err(|e| robot(format!("{robot_name} cannot speak"), Some(Box::new(e))))
    }

    fn run_task(&mut self, c: &Condition, p: &Participant) -> Result<RunRecord, StudyError> {
        let scenario = self.scenario(c)?;
        let trial = p.conditions.iter().position(|x| x == &c.id).unwrap_or(0) as u64;
        let seed = self.seed + 1000 * p.position as u64 + trial;
        (self.announce)(&format!(
            "task {} (condition {}, seed {seed})",
            scenario.source, c.id
        ));
        let report = run_scenario(&scenario, Some(seed), &mut Quiet)
            .map_err(|e| robot(format!("the task of condition {}", c.id), Some(Box::new(e))))?;
        Ok(record(&report, c, p, &scenario.source))
    }
}

/// What a study keeps of a run: its figures and the whole report.
pub fn record(r: &RunReport, c: &Condition, p: &Participant, scenario: &str) -> RunRecord {
    RunRecord {
        code: p.code.clone(),
        condition: c.id.clone(),
        scenario: scenario.to_string(),
        completed: r.completed,
        time_s: r.time_s,
        idle_s: r
            .agents
            .iter()
            .filter(|a| a.kind == "human")
            .map(|a| a.idle_s)
            .sum(),
        collisions: r.collisions.len() as u32,
        faults: r.faults.len() as u32,
        dialogue: r
            .dialogue
            .iter()
            .map(|t| format!("{}: {}", t.speaker, t.text))
            .collect::<Vec<_>>()
            .join("\n"),
        report: serde_json::to_string(r).unwrap_or_default(),
    }
}

#[cfg(test)]
mod tests {
    use super::with_fields;

    #[test]
    fn a_condition_replaces_top_level_fields_and_keeps_the_rest_as_written() {
        let text = "name: tea\nallocation: seed\nagents:\n  humans:\n    - { name: h, answers: { cup: yes } }\ndialogue: human\n";
        let mut set = std::collections::BTreeMap::new();
        set.insert("allocation".to_string(), serde_json::json!("time"));
        set.insert("agents".to_string(), serde_json::json!({"robots": []}));
        let out = with_fields(text, &set);
        assert_eq!(
            out,
            "name: tea\ndialogue: human\nagents: {\"robots\":[]}\nallocation: \"time\"\n"
        );
    }
}
