//! From a study's stored answers to its tables: the variables the protocol names (subscales,
//! items, aliases, run figures, per condition), each participant's value of each, and the
//! analysis the protocol asks for (descriptives and Cronbach's alpha per subscale, one-sample
//! and paired t-tests, the Pearson matrix, counts of choices, scatter plots with their line).
//! A test uses every participant with a value for each of its variables (listwise), and says
//! its N.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::protocol::{ItemKind, Study};
use crate::stats::{self, Correlation, Descriptive, TTest};
use crate::store::{Answer, Participant, RunRecord, Store};
use crate::StudyError;

/// A number per participant that the protocol can name.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    source: Source,
    /// The condition of a per-trial value.
    condition: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
enum Source {
    /// The mean of these items' scored answers (`questionnaire.item`).
    Mean(Vec<String>),
    Run(RunField),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum RunField {
    Time,
    Idle,
    Collisions,
    Faults,
}

impl Variable {
    /// `NAME` or `NAME@CONDITION`: a subscale, a `variables` alias, `questionnaire.item` of a
    /// rated or numeric item, or `run.time_s|idle_s|collisions|faults`. A per-trial value
    /// needs its condition.
    pub fn resolve(study: &Study, name: &str) -> Result<Variable, String> {
        let (base, condition) = match name.split_once('@') {
            Some((b, c)) => {
                if study.condition(c).is_none() {
                    return Err(format!("{name}: no condition {c}"));
                }
                (b, Some(c.to_string()))
            }
            None => (name, None),
        };
        let base = study
            .variables
            .get(base)
            .map(String::as_str)
            .unwrap_or(base);
        let per_trial = study.per_trial();
        let (source, trial) = if let Some(field) = base.strip_prefix("run.") {
            let f = match field {
                "time_s" => RunField::Time,
                "idle_s" => RunField::Idle,
                "collisions" => RunField::Collisions,
                "faults" => RunField::Faults,
                _ => {
                    return Err(format!(
                        "{name}: run figures are time_s, idle_s, collisions, faults"
                    ))
                }
            };
            (Source::Run(f), true)
        } else if let Some((_, items)) = study.subscales().into_iter().find(|(s, _)| s == base) {
            let trial = items
                .iter()
                .any(|i| per_trial.contains(i.split('.').next().unwrap_or("")));
            (Source::Mean(items), trial)
        } else if let Some((q, it)) = study.item(base) {
            if !matches!(it.kind, ItemKind::Rating { .. } | ItemKind::Number { .. }) {
                return Err(format!("{name}: {base} is not a rated or numeric item"));
            }
            (
                Source::Mean(vec![base.to_string()]),
                per_trial.contains(&q.id),
            )
        } else {
            return Err(format!(
                "{name}: not a subscale, an item (questionnaire.item), a variable or a run figure"
            ));
        };
        match (trial, &condition) {
            (true, None) => Err(format!(
                "{name}: a per-trial value needs its condition ({base}@CONDITION)"
            )),
            (false, Some(c)) => Err(format!("{name}: {base} is not per trial, drop @{c}")),
            _ => Ok(Variable {
                name: name.to_string(),
                source,
                condition,
            }),
        }
    }

    /// This participant's value, if they have one.
    pub fn value(&self, study: &Study, data: &Data, code: &str) -> Option<f64> {
        let cond = self.condition.as_deref().unwrap_or("");
        match &self.source {
            Source::Run(f) => {
                let r = data
                    .runs
                    .iter()
                    .find(|r| r.code == code && r.condition == cond)?;
                Some(match f {
                    RunField::Time => r.time_s,
                    RunField::Idle => r.idle_s,
                    RunField::Collisions => r.collisions as f64,
                    RunField::Faults => r.faults as f64,
                })
            }
            Source::Mean(items) => {
                let mut sum = 0.0;
                for i in items {
                    let (q, it) = study.item(i)?;
                    let a = data.answer(code, &q.id, cond, &it.id)?;
                    sum += it.scored(study, a.number?);
                }
                Some(sum / items.len() as f64)
            }
        }
    }
}

/// Everything stored, loaded once.
pub struct Data {
    pub participants: Vec<Participant>,
    pub answers: Vec<Answer>,
    pub runs: Vec<RunRecord>,
    index: BTreeMap<(String, String, String, String), usize>,
}

impl Data {
    pub fn load(store: &Store) -> Result<Data, StudyError> {
        let answers = store.answers(None)?;
        let index = answers
            .iter()
            .enumerate()
            .map(|(k, a)| {
                (
                    (
                        a.code.clone(),
                        a.questionnaire.clone(),
                        a.condition.clone(),
                        a.item.clone(),
                    ),
                    k,
                )
            })
            .collect();
        Ok(Data {
            participants: store.participants()?,
            answers,
            runs: store.runs()?,
            index,
        })
    }

    pub fn answer(&self, code: &str, q: &str, condition: &str, item: &str) -> Option<&Answer> {
        let k = self
            .index
            .get(&(code.into(), q.into(), condition.into(), item.into()))?;
        self.answers.get(*k)
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    pub study: String,
    pub participants: usize,
    pub finished: usize,
    pub descriptives: Vec<Named<Descriptive>>,
    pub reliability: Vec<Reliability>,
    pub test_value: f64,
    pub one_sample: Vec<Named<TTest>>,
    pub paired: Vec<Paired>,
    pub correlations: Matrix,
    pub counts: Vec<Counts>,
    pub agree: Vec<Agree>,
    pub scatter: Vec<Scatter>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Named<T> {
    pub variable: String,
    #[serde(flatten)]
    pub value: T,
}

#[derive(Debug, Clone, Serialize)]
pub struct Reliability {
    pub subscale: String,
    pub condition: Option<String>,
    pub items: usize,
    pub n: usize,
    /// NaN (null in JSON) for a subscale of one item.
    pub alpha: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Paired {
    pub a: String,
    pub b: String,
    #[serde(flatten)]
    pub test: TTest,
}

#[derive(Debug, Clone, Serialize)]
pub struct Matrix {
    pub variables: Vec<String>,
    /// `cells[i][j]`: variables i and j.
    pub cells: Vec<Vec<Correlation>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Counts {
    pub of: String,
    pub counts: Vec<(String, usize)>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Agree {
    pub a: String,
    pub b: String,
    pub same: usize,
    pub different: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct Scatter {
    pub x: String,
    pub y: String,
    pub points: Vec<(f64, f64)>,
    pub intercept: f64,
    pub slope: f64,
    pub r: f64,
}

/// Each participant's values of `vars`, for those who have all of them.
pub fn complete(study: &Study, data: &Data, vars: &[Variable]) -> Vec<Vec<f64>> {
    let mut cols = vec![Vec::new(); vars.len()];
    for p in &data.participants {
        let vals: Option<Vec<f64>> = vars.iter().map(|v| v.value(study, data, &p.code)).collect();
        if let Some(vals) = vals {
            for (c, v) in cols.iter_mut().zip(vals) {
                c.push(v);
            }
        }
    }
    cols
}

fn resolve(study: &Study, name: &str) -> Result<Variable, StudyError> {
    Variable::resolve(study, name).map_err(|reason| StudyError::Analysis { reason })
}

/// Analyse what `store` holds as its protocol asks.
pub fn analyze(study: &Study, data: &Data) -> Result<Analysis, StudyError> {
    let spec = &study.analysis;
    let mut descriptives = Vec::new();
    let mut reliability = Vec::new();
    for (subscale, items, condition) in subscale_instances(study) {
        let name = match &condition {
            Some(c) => format!("{subscale}@{c}"),
            None => subscale.clone(),
        };
        let v = resolve(study, &name)?;
        let x = &complete(study, data, std::slice::from_ref(&v))[0];
        if !x.is_empty() {
            descriptives.push(Named {
                variable: name,
                value: stats::describe(x),
            });
        }
        let item_vars = items
            .iter()
            .map(|i| resolve(study, &with(i, &condition)))
            .collect::<Result<Vec<_>, _>>()?;
        let cols = complete(study, data, &item_vars);
        reliability.push(Reliability {
            subscale,
            condition,
            items: items.len(),
            n: cols[0].len(),
            alpha: stats::cronbach_alpha(&cols),
        });
    }
    let one_sample = spec
        .one_sample
        .iter()
        .map(|n| {
            let v = resolve(study, n)?;
            let x = &complete(study, data, &[v])[0];
            Ok(Named {
                variable: n.clone(),
                value: stats::one_sample(x, spec.test_value),
            })
        })
        .collect::<Result<Vec<_>, StudyError>>()?;
    let paired = spec
        .paired
        .iter()
        .map(|[a, b]| {
            let cols = complete(study, data, &[resolve(study, a)?, resolve(study, b)?]);
            Ok(Paired {
                a: a.clone(),
                b: b.clone(),
                test: stats::paired(&cols[0], &cols[1]),
            })
        })
        .collect::<Result<Vec<_>, StudyError>>()?;
    let correlations = matrix(study, data, &spec.correlations)?;
    let scatter = spec
        .scatter
        .iter()
        .map(|[x, y]| {
            let cols = complete(study, data, &[resolve(study, x)?, resolve(study, y)?]);
            let (intercept, slope) = stats::fit_line(&cols[0], &cols[1]);
            Ok(Scatter {
                x: x.clone(),
                y: y.clone(),
                points: cols[0]
                    .iter()
                    .copied()
                    .zip(cols[1].iter().copied())
                    .collect(),
                intercept,
                slope,
                r: stats::pearson(&cols[0], &cols[1]).r,
            })
        })
        .collect::<Result<Vec<_>, StudyError>>()?;
    Ok(Analysis {
        study: study.name.clone(),
        participants: data.participants.len(),
        finished: data
            .participants
            .iter()
            .filter(|p| p.finished.is_some())
            .count(),
        descriptives,
        reliability,
        test_value: spec.test_value,
        one_sample,
        paired,
        correlations,
        counts: spec.counts.iter().map(|c| counts(study, data, c)).collect(),
        agree: spec
            .agree
            .iter()
            .map(|[a, b]| agree(study, data, a, b))
            .collect(),
        scatter,
    })
}

fn with(name: &str, condition: &Option<String>) -> String {
    match condition {
        Some(c) => format!("{name}@{c}"),
        None => name.to_string(),
    }
}

/// Each subscale once, or once per condition when it is answered per trial.
fn subscale_instances(study: &Study) -> Vec<(String, Vec<String>, Option<String>)> {
    let per_trial = study.per_trial();
    let mut out = Vec::new();
    for (s, items) in study.subscales() {
        let trial = items
            .iter()
            .any(|i| per_trial.contains(i.split('.').next().unwrap_or("")));
        if trial {
            for c in &study.conditions {
                out.push((s.clone(), items.clone(), Some(c.id.clone())));
            }
        } else {
            out.push((s, items, None));
        }
    }
    out
}

fn matrix(study: &Study, data: &Data, names: &[String]) -> Result<Matrix, StudyError> {
    let vars = names
        .iter()
        .map(|n| resolve(study, n))
        .collect::<Result<Vec<_>, _>>()?;
    let mut cells = Vec::new();
    for a in &vars {
        let mut row = Vec::new();
        for b in &vars {
            let cols = complete(study, data, &[a.clone(), b.clone()]);
            row.push(if a == b {
                Correlation {
                    n: cols[0].len(),
                    r: 1.0,
                    p: f64::NAN,
                }
            } else {
                stats::pearson(&cols[0], &cols[1])
            });
        }
        cells.push(row);
    }
    Ok(Matrix {
        variables: names.to_vec(),
        cells,
    })
}

/// The stored answers to a counted question, by participant.
fn answers_of(study: &Study, data: &Data, name: &str) -> (Vec<String>, BTreeMap<String, String>) {
    let Some((q, item, values)) = study.answer_options(name) else {
        return (Vec::new(), BTreeMap::new());
    };
    let by = data
        .answers
        .iter()
        .filter(|a| a.questionnaire == q && a.item == item && a.condition.is_empty())
        .map(|a| (a.code.clone(), a.value.clone()))
        .collect();
    (values, by)
}

fn counts(study: &Study, data: &Data, name: &str) -> Counts {
    let (values, by) = answers_of(study, data, name);
    Counts {
        of: name.to_string(),
        counts: values
            .iter()
            .map(|v| (v.clone(), by.values().filter(|a| *a == v).count()))
            .collect(),
    }
}

fn agree(study: &Study, data: &Data, a: &str, b: &str) -> Agree {
    let (_, x) = answers_of(study, data, a);
    let (_, y) = answers_of(study, data, b);
    let both: Vec<bool> = x
        .iter()
        .filter_map(|(code, v)| Some(y.get(code)? == v))
        .collect();
    Agree {
        a: a.to_string(),
        b: b.to_string(),
        same: both.iter().filter(|s| **s).count(),
        different: both.iter().filter(|s| !**s).count(),
    }
}
