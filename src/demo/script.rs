//! SCRIPT.yaml: what the simulated teacher does in `teamtree demo` — who they are, how they
//! answer the robot, and the order in which they move the objects in each demonstration.
//!
//! ```yaml
//! task: assemble this tabletop          # fills {task} in the robot's questions
//! person: { name: human1, speed: 0.5 }
//! demos:
//!   - good: [blue_leg, green_leg, yellow_bar, pink_bar, orange_top]
//!   - good: [green_leg, blue_leg, pink_bar, yellow_bar, orange_top]
//!     ready: "No"                       # the person declines: skipped, and recorded as such
//!   - bad: [pink_bar, purple_top]       # bad ones may stop part way
//! ```
//!
//! The script says what the person does; what ends up in DEMOS.yaml is what the robot saw.

use std::collections::BTreeSet;

use serde::Deserialize;
use teamtree_semantic::{classify_answer, Answer};
use teamtree_sim::Point;

use super::error::DemoError;

/// The robot's question before every demonstration.
pub const READY_QUESTION: &str =
    "Are you ready to demonstrate how to {task}? Please answer \"Yes\" or \"No\".";
/// The robot's question before a bad demonstration.
pub const BAD_QUESTION: &str =
    "Will you demonstrate a bad task now, a wrong way to {task}? Please answer \"Yes\" or \"No\".";

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScriptFile {
    /// What the demonstrations show, for the questions (default: the scenario's name).
    #[serde(default)]
    task: Option<String>,
    /// The question before each demonstration; `{task}` is replaced.
    #[serde(default)]
    ask_ready: Option<String>,
    /// The question before each bad demonstration; `{task}` is replaced.
    #[serde(default)]
    ask_bad: Option<String>,
    #[serde(default)]
    person: PersonFile,
    demos: Vec<DemoFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PersonFile {
    #[serde(default = "default_name")]
    name: String,
    /// Hand speed, m/s.
    #[serde(default = "default_speed")]
    speed: f64,
    /// Where the hand rests, table frame.
    #[serde(default = "default_rest")]
    rest: Point,
}

impl Default for PersonFile {
    fn default() -> Self {
        PersonFile {
            name: default_name(),
            speed: default_speed(),
            rest: default_rest(),
        }
    }
}

fn default_name() -> String {
    "human1".into()
}
fn default_speed() -> f64 {
    0.5
}
fn default_rest() -> Point {
    [0.45, 0.0, 0.10]
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct DemoFile {
    #[serde(default)]
    good: Option<Vec<String>>,
    #[serde(default)]
    bad: Option<Vec<String>>,
    /// The answer to "Are you ready ...?" (default "Yes").
    #[serde(default)]
    ready: Option<String>,
    /// Bad demonstrations: the answer to "Will you demonstrate a bad task ...?" (default "Yes").
    #[serde(default)]
    willing: Option<String>,
}

/// Good or bad.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Good,
    Bad,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Good => "good",
            Kind::Bad => "bad",
        }
    }
}

impl std::fmt::Display for Kind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One scripted demonstration, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptedDemo {
    pub kind: Kind,
    /// The objects in the order the person moves them.
    pub order: Vec<String>,
    /// What the person says to "Are you ready ...?".
    pub ready: String,
    /// What the person says to "Will you demonstrate a bad task ...?" (bad ones).
    pub willing: String,
}

/// The simulated teacher.
#[derive(Debug, Clone, PartialEq)]
pub struct Teacher {
    pub name: String,
    pub speed: f64,
    pub rest: Point,
}

/// A checked script.
#[derive(Debug, Clone, PartialEq)]
pub struct Script {
    pub task: String,
    pub ask_ready: String,
    pub ask_bad: String,
    pub person: Teacher,
    pub demos: Vec<ScriptedDemo>,
    pub source: String,
}

impl Script {
    /// Parse and check a script against the scenario's objects; `source` names it in errors,
    /// `scenario_name` fills `{task}` when the script has no `task`.
    pub fn parse(
        text: &str,
        source: &str,
        objects: &[String],
        scenario_name: &str,
    ) -> Result<Script, DemoError> {
        let bad = |field: String, reason: String| DemoError::Script {
            source_name: source.to_string(),
            field,
            reason,
        };
        let file: ScriptFile =
            serde_saphyr::from_str(text).map_err(|e| bad(String::new(), e.to_string()))?;
        let p = &file.person;
        if p.name.trim().is_empty() {
            return Err(bad("person.name".into(), "empty".into()));
        }
        if !(p.speed.is_finite() && p.speed > 0.0) {
            return Err(bad(
                "person.speed".into(),
                format!("{} must be a positive number of m/s", p.speed),
            ));
        }
        if !p.rest.iter().all(|v| v.is_finite()) {
            return Err(bad(
                "person.rest".into(),
                format!("{:?} holds a non-finite value", p.rest),
            ));
        }
        if file.demos.is_empty() {
            return Err(bad("demos".into(), "no demonstrations".into()));
        }
        let known: BTreeSet<&str> = objects.iter().map(String::as_str).collect();
        let answer = |field: String, a: &Option<String>| -> Result<String, DemoError> {
            let a = a.clone().unwrap_or_else(|| "Yes".to_string());
            match classify_answer(&a) {
                Answer::Yes | Answer::No => Ok(a),
                Answer::Unknown => Err(bad(field, format!("'{a}' is neither a yes nor a no"))),
            }
        };
        let mut demos = Vec::with_capacity(file.demos.len());
        for (i, d) in file.demos.iter().enumerate() {
            let (kind, list) = match (&d.good, &d.bad) {
                (Some(g), None) => (Kind::Good, g),
                (None, Some(b)) => (Kind::Bad, b),
                (Some(_), Some(_)) => {
                    return Err(bad(
                        format!("demos[{i}]"),
                        "give either `good` or `bad`, not both".into(),
                    ))
                }
                (None, None) => {
                    return Err(bad(
                        format!("demos[{i}]"),
                        "needs a `good` or a `bad` list of objects".into(),
                    ))
                }
            };
            let f = format!("demos[{i}].{kind}");
            if list.is_empty() {
                return Err(bad(
                    f,
                    "empty: name the objects in the order they are moved".into(),
                ));
            }
            let mut seen = BTreeSet::new();
            for (j, o) in list.iter().enumerate() {
                if !known.contains(o.as_str()) {
                    return Err(bad(
                        format!("{f}[{j}]"),
                        format!(
                            "no object '{o}' in the scenario (it has {})",
                            objects.join(", ")
                        ),
                    ));
                }
                if !seen.insert(o.as_str()) {
                    return Err(bad(format!("{f}[{j}]"), format!("'{o}' is moved twice")));
                }
            }
            if kind == Kind::Good && d.willing.is_some() {
                return Err(bad(
                    format!("demos[{i}].willing"),
                    "only bad demonstrations are asked whether the person is willing".into(),
                ));
            }
            demos.push(ScriptedDemo {
                kind,
                order: list.clone(),
                ready: answer(format!("demos[{i}].ready"), &d.ready)?,
                willing: answer(format!("demos[{i}].willing"), &d.willing)?,
            });
        }
        let template = |t: &Option<String>, default: &str, field: &str| {
            let t = t.clone().unwrap_or_else(|| default.to_string());
            if t.trim().is_empty() {
                Err(bad(field.into(), "empty question".into()))
            } else {
                Ok(t)
            }
        };
        Ok(Script {
            task: file
                .task
                .clone()
                .filter(|t| !t.trim().is_empty())
                .unwrap_or_else(|| scenario_name.to_string()),
            ask_ready: template(&file.ask_ready, READY_QUESTION, "ask_ready")?,
            ask_bad: template(&file.ask_bad, BAD_QUESTION, "ask_bad")?,
            person: Teacher {
                name: p.name.clone(),
                speed: p.speed,
                rest: p.rest,
            },
            demos,
            source: source.to_string(),
        })
    }

    /// Read and check a script file.
    pub fn load(
        path: &std::path::Path,
        objects: &[String],
        scenario_name: &str,
    ) -> Result<Script, DemoError> {
        let text = std::fs::read_to_string(path).map_err(|e| DemoError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Script::parse(&text, &path.display().to_string(), objects, scenario_name)
    }

    /// A question with `{task}` filled in.
    pub fn question(&self, template: &str) -> String {
        template.replace("{task}", &self.task)
    }
}

/// Whether an answer (already checked to be one or the other) is a yes.
pub fn is_yes(answer: &str) -> bool {
    classify_answer(answer) == Answer::Yes
}
