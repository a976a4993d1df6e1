//! Confirm, then execute (seed 6.3.2–6.3.3): learn a tree from the demonstrations, show it,
//! ask whether it is the task; "no" learns again (the seed's GA under the next seed), "yes"
//! runs it with the team runtime on the twin — the scenario with its tree replaced by the
//! learned one, through `teamtree::run::run_scenario`.

use teamtree_learn::{ambiguity, learn, Demos, GaConfig, Learned, Method};
use teamtree_semantic::{classify_answer, Answer};
use teamtree_tree::{yaml::YamlNode, Node};

use super::error::DemoError;
use crate::run::{run_scenario, Observer, RunReport, Scenario, PLACED_WITHIN};

/// The question after showing the learned tree.
pub const CONFIRM_QUESTION: &str =
    "Is this the task you showed me? Please answer \"Yes\" or \"No\".";

/// How to learn, and how often to try.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnSettings {
    /// The first try's method; tries after a "no" use the seed's GA (inference is
    /// deterministic and would give the same tree again).
    pub method: Method,
    pub config: GaConfig,
    /// Seed of the first try; try `k` uses `seed + k`.
    pub seed: u64,
    /// Give up after this many "no"s.
    pub tries: usize,
    /// Before asking for the confirmation, ask up to this many questions that separate the
    /// learned tree from another that fits the demonstrations as well ("May I also do it in
    /// this order: ...?", `teamtree_learn::ambiguity`); each answer becomes a demonstration and
    /// the tree is learned again. 0: the seed's plain confirmation.
    pub questions: usize,
}

impl Default for LearnSettings {
    fn default() -> Self {
        LearnSettings {
            method: Method::Infer,
            config: GaConfig::default(),
            seed: 0,
            tries: 3,
            questions: 0,
        }
    }
}

/// A tree the person said yes to.
#[derive(Debug, Clone)]
pub struct Confirmed {
    pub learned: Learned,
    pub method: Method,
    pub seed: u64,
    /// Which try (0 = the first).
    pub attempt: usize,
}

/// Who confirms a learned tree: given the tree and the question, the answer (`None`: no
/// more answers, e.g. standard input closed).
pub type Confirmer<'a> = dyn FnMut(&Node, &str) -> Result<Option<String>, DemoError> + 'a;

/// Learn, show (`say`), ask (`ask` returns the person's answer, `None` when there is none),
/// and learn again on "no". An answer that is neither yes nor no is asked once more, then
/// taken as "no".
pub fn learn_and_confirm(
    demos: &Demos,
    settings: &LearnSettings,
    ask: &mut Confirmer<'_>,
    say: &mut dyn FnMut(&str, &str),
) -> Result<Confirmed, DemoError> {
    let mut demos = demos.clone();
    let mut method = settings.method;
    for attempt in 0..settings.tries {
        let seed = settings.seed.wrapping_add(attempt as u64);
        let mut learned = learn_and_show(&demos, method, settings, seed, say)?;
        if attempt == 0 {
            learned = separate(&mut demos, learned, settings, ask, say)?;
        }
        let mut yes = false;
        for round in 0..2 {
            say("robot", CONFIRM_QUESTION);
            let answer =
                ask(&learned.tree, CONFIRM_QUESTION)?.ok_or_else(|| DemoError::NoAnswer {
                    question: CONFIRM_QUESTION.to_string(),
                })?;
            say("person", answer.trim());
            match classify_answer(&answer) {
                Answer::Yes => {
                    yes = true;
                    break;
                }
                Answer::No => break,
                Answer::Unknown if round == 0 => say(
                    "robot",
                    "Sorry, I did not understand. Please answer \"Yes\" or \"No\".",
                ),
                Answer::Unknown => {}
            }
        }
        if yes {
            return Ok(Confirmed {
                learned,
                method,
                seed,
                attempt,
            });
        }
        say("robot", "Let me think again.");
        method = Method::SeedGa;
    }
    Err(DemoError::NotConfirmed {
        tries: settings.tries,
    })
}

fn learn_and_show(
    demos: &Demos,
    method: Method,
    settings: &LearnSettings,
    seed: u64,
    say: &mut dyn FnMut(&str, &str),
) -> Result<Learned, DemoError> {
    let learned = learn(demos, method, &settings.config, seed, &mut |_| {}).map_err(|e| {
        DemoError::Learn {
            reason: e.to_string(),
        }
    })?;
    say(
        "robot",
        &format!(
            "learned ({}, seed {seed}):\n{}{}",
            method.name(),
            teamtree_tree::render_ascii(&learned.tree),
            learned.tree
        ),
    );
    Ok(learned)
}

/// Up to `settings.questions` questions: first whether a good demonstration that looks like a
/// mistake was one (yes: it is left out, and the next suspect among the rest is asked about;
/// no: the demonstrations are taken as meant), then questions that tell `learned` from another tree the demonstrations fit
/// as well (each answer joins `demos`, yes: good, no: bad); the tree is learned again after
/// each. Stops when nothing is left open or an answer is neither yes nor no.
fn separate(
    demos: &mut Demos,
    mut learned: Learned,
    settings: &LearnSettings,
    ask: &mut Confirmer<'_>,
    say: &mut dyn FnMut(&str, &str),
) -> Result<Learned, DemoError> {
    let mut budget = settings.questions;
    while budget > 0 {
        let Some(s) = ambiguity::suspect(demos) else {
            break;
        };
        budget -= 1;
        let text = format!(
            "Was this demonstration a mistake: {}? Please answer \"Yes\" or \"No\".",
            names(demos, &demos.good[s.index])
        );
        if yes_or_no(&learned, &text, ask, say)? != Answer::Yes {
            break;
        }
        demos.good.remove(s.index);
        learned = learn_and_show(demos, Method::Infer, settings, settings.seed, say)?;
    }
    for _ in 0..budget {
        let Some(q) = ambiguity::question(&learned.expr, demos) else {
            break;
        };
        let text = format!(
            "May I also do it in this order: {}? Please answer \"Yes\" or \"No\".",
            names(demos, &q.sequence)
        );
        match yes_or_no(&learned, &text, ask, say)? {
            Answer::Yes => demos.good.push(q.sequence),
            Answer::No => demos.bad.push(q.sequence),
            Answer::Unknown => break,
        }
        learned = learn_and_show(demos, Method::Infer, settings, settings.seed, say)?;
    }
    Ok(learned)
}

/// The objects of `sequence`, by name, in order.
fn names(demos: &Demos, sequence: &[u8]) -> String {
    let names: Vec<&str> = sequence.iter().map(|o| demos.alphabet.name(*o)).collect();
    names.join(", ")
}

/// Ask `text` with `learned` shown; the person's answer, read as yes, no or neither.
fn yes_or_no(
    learned: &Learned,
    text: &str,
    ask: &mut Confirmer<'_>,
    say: &mut dyn FnMut(&str, &str),
) -> Result<Answer, DemoError> {
    say("robot", text);
    let answer = ask(&learned.tree, text)?.ok_or_else(|| DemoError::NoAnswer {
        question: text.to_string(),
    })?;
    say("person", answer.trim());
    Ok(classify_answer(&answer))
}

/// The scenario with its tree replaced by `tree`, checked as a scenario file would be (every
/// object the tree names must be on the table, PLACE behaviors only).
pub fn with_tree(s: &Scenario, tree: &Node) -> Result<Scenario, DemoError> {
    let mut changed = s.clone();
    changed.file.tree = Some(YamlNode::Text(tree.to_string()));
    changed.file.request = None;
    changed.conversation.clear();
    let mut everyone = s.file.agents.robot_names();
    everyone.extend(s.file.agents.human_names());
    changed
        .with_only(&everyone)
        .map_err(|e| DemoError::TreeDoesNotFit {
            scenario: s.source.clone(),
            reason: e.to_string(),
        })
}

/// Run `tree` in the scenario on the twin (the scenario's backend), with the team runtime.
pub fn execute(
    s: &Scenario,
    tree: &Node,
    seed: Option<u64>,
    observer: &mut dyn Observer,
) -> Result<RunReport, DemoError> {
    let scenario = with_tree(s, tree)?;
    run_scenario(&scenario, seed, observer).map_err(|e| DemoError::Run {
        reason: e.to_string(),
    })
}

/// What keeps a run from counting as done with its objects assembled: not completed, or an
/// object neither at its target (within [`PLACED_WITHIN`]) nor where it started (an unchosen
/// alternative of an OR stays there). Empty when assembled.
pub fn unassembled(s: &Scenario, r: &RunReport) -> Vec<String> {
    let mut out = Vec::new();
    if !r.completed {
        out.push(format!("the run did not complete in {:.1} s", r.time_s));
    }
    for o in &r.objects {
        if o.error_m <= PLACED_WITHIN {
            continue;
        }
        let Some(start) = s
            .file
            .objects
            .iter()
            .find(|x| x.name == o.name)
            .map(|x| x.pose)
        else {
            out.push(format!(
                "the twin has an object '{}' the scenario lacks",
                o.name
            ));
            continue;
        };
        let moved = (0..3)
            .map(|k| (o.position[k] - start[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        if moved > PLACED_WITHIN {
            out.push(format!(
                "the {} is {:.0} mm from its target and {:.0} mm from where it started",
                o.name,
                o.error_m * 1e3,
                moved * 1e3
            ));
        }
    }
    out
}
