//! A study file (YAML): the conditions and their order per participant, the questionnaires
//! (items on named scales, reverse-scored items, subscales), the steps of a session, the
//! variables derived from answers (Table 5.1: national origin -> the homophilic topic), what the
//! analysis reports, and how a simulated participant answers. [`Study::parse`] checks it all and
//! names the place of the first thing wrong.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

use crate::StudyError;

/// A checked study.
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    pub name: String,
    pub description: String,
    pub scales: BTreeMap<String, Scale>,
    pub conditions: Vec<Condition>,
    pub order: Order,
    pub derive: BTreeMap<String, Derived>,
    pub questionnaires: Vec<Questionnaire>,
    pub steps: Vec<Step>,
    pub variables: BTreeMap<String, String>,
    pub analysis: AnalysisSpec,
    pub simulate: SimulateSpec,
}

/// A rating scale: whole numbers from `min` to `max`, with a label per point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scale {
    pub min: i64,
    pub max: i64,
    #[serde(default)]
    pub labels: Vec<String>,
}

/// One condition: what a robot does differently.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    pub id: String,
    /// What a participant sees it called (e.g. "Blue NAO").
    #[serde(default)]
    pub label: String,
    /// What the robot says in a `say` step: one text, or one per value of `speech_by`
    /// (with `default` for the rest). `{name}` is replaced by a derived variable or `label`.
    #[serde(default)]
    pub speech: Option<Speech>,
    /// The derived variable that picks the speech (when `speech` is a map).
    #[serde(default)]
    pub speech_by: Option<String>,
    /// The scenario a `task` step runs (relative to the study file).
    #[serde(default)]
    pub scenario: Option<String>,
    /// Top-level scenario fields this condition sets (e.g. `allocation: seed`).
    #[serde(default)]
    pub set: BTreeMap<String, serde_json::Value>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Speech {
    One(String),
    By(BTreeMap<String, String>),
}

/// The order of conditions per participant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Order {
    /// The file's order for everyone (the seed: the homophilic robot first).
    #[default]
    Fixed,
    /// A balanced Latin square: participant k gets row k mod n (n conditions; for an even
    /// n every condition precedes every other equally often).
    Counterbalanced,
}

/// A variable derived from an answer.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Derived {
    /// `questionnaire.item`.
    pub from: String,
    pub map: BTreeMap<String, String>,
    pub otherwise: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct Questionnaire {
    pub id: String,
    pub title: String,
    pub items: Vec<Item>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Item {
    pub id: String,
    pub text: String,
    pub kind: ItemKind,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ItemKind {
    /// A rating on a scale; counts toward its subscale (reversed: max + min - answer).
    Rating {
        scale: String,
        subscale: String,
        reverse: bool,
    },
    Choice {
        options: Vec<String>,
    },
    Number {
        min: f64,
        max: f64,
    },
    Text,
}

/// One step of a session. `trials` repeats its steps once per condition, in the
/// participant's order.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Step {
    /// A consent text; the participant agrees on the page.
    Consent(String),
    /// A questionnaire, by id (inside `trials`: answered once per condition).
    Questionnaire(String),
    /// The condition's robot says the condition's speech through the HAL `Speech`.
    Say(String),
    /// The condition's scenario runs (the text is what the page shows meanwhile).
    Task(String),
    /// A forced choice (options default to the conditions' labels).
    Choice(ChoiceStep),
    Trials(Vec<Step>),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChoiceStep {
    pub id: String,
    pub text: String,
    #[serde(default)]
    pub options: Vec<String>,
}

/// What `study analyze` reports. Names are variables: a subscale, an item
/// (`questionnaire.item`), a name from `variables`, a run figure (`run.time_s`,
/// `run.idle_s`, `run.collisions`, `run.faults`); `NAME@CONDITION` for per-trial values.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    #[serde(default = "three")]
    pub test_value: f64,
    #[serde(default)]
    pub one_sample: Vec<String>,
    #[serde(default)]
    pub paired: Vec<[String; 2]>,
    #[serde(default)]
    pub correlations: Vec<String>,
    #[serde(default)]
    pub scatter: Vec<[String; 2]>,
    /// Answers counted in a chart (a choice's id or `questionnaire.item`).
    #[serde(default)]
    pub counts: Vec<String>,
    /// Pairs counted as "the same answer" vs "different" (Fig. 5.3c).
    #[serde(default)]
    pub agree: Vec<[String; 2]>,
}

fn three() -> f64 {
    3.0
}

/// How `study simulate` answers: ratings are `mean + sd * factor + noise`, rounded and
/// clamped, one factor per subscale, each correlated with a shared latent by `correlation`;
/// `shift` moves a subscale's mean in a condition; `choices` gives an option's probability.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateSpec {
    #[serde(default)]
    pub means: BTreeMap<String, f64>,
    #[serde(default = "one")]
    pub sd: f64,
    #[serde(default = "half")]
    pub noise: f64,
    #[serde(default = "half")]
    pub correlation: f64,
    #[serde(default)]
    pub shift: BTreeMap<String, BTreeMap<String, f64>>,
    #[serde(default)]
    pub choices: BTreeMap<String, BTreeMap<String, f64>>,
}

impl Default for SimulateSpec {
    fn default() -> Self {
        SimulateSpec {
            means: BTreeMap::new(),
            sd: 1.0,
            noise: 0.5,
            correlation: 0.5,
            shift: BTreeMap::new(),
            choices: BTreeMap::new(),
        }
    }
}

fn one() -> f64 {
    1.0
}
fn half() -> f64 {
    0.5
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    study: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    scales: BTreeMap<String, Scale>,
    conditions: Vec<Condition>,
    #[serde(default)]
    order: Order,
    #[serde(default)]
    derive: BTreeMap<String, Derived>,
    questionnaires: Vec<RawQuestionnaire>,
    steps: Vec<Step>,
    #[serde(default)]
    variables: BTreeMap<String, String>,
    #[serde(default)]
    analysis: AnalysisSpec,
    #[serde(default)]
    simulate: SimulateSpec,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawQuestionnaire {
    id: String,
    #[serde(default)]
    title: String,
    items: Vec<RawItem>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawItem {
    id: String,
    text: String,
    #[serde(default)]
    scale: Option<String>,
    #[serde(default)]
    subscale: Option<String>,
    #[serde(default)]
    reverse: bool,
    #[serde(default)]
    choice: Option<Vec<String>>,
    #[serde(default)]
    number: Option<[f64; 2]>,
    #[serde(default)]
    free_text: bool,
}

/// Where in a study file something is wrong.
fn bad(source: &str, place: impl Into<String>, reason: impl Into<String>) -> StudyError {
    StudyError::Protocol {
        source_name: source.to_string(),
        place: place.into(),
        reason: reason.into(),
    }
}

impl Study {
    /// Parse and check a study file; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Study, StudyError> {
        let raw: RawStudy =
            serde_saphyr::from_str(text).map_err(|e| bad(source, "", e.to_string()))?;
        let questionnaires = raw
            .questionnaires
            .into_iter()
            .map(|q| questionnaire(q, &raw.scales, source))
            .collect::<Result<Vec<_>, _>>()?;
        let study = Study {
            name: raw.study,
            description: raw.description,
            scales: raw.scales,
            conditions: raw.conditions,
            order: raw.order,
            derive: raw.derive,
            questionnaires,
            steps: raw.steps,
            variables: raw.variables,
            analysis: raw.analysis,
            simulate: raw.simulate,
        };
        study.check(source)?;
        Ok(study)
    }

    pub fn load(path: &std::path::Path) -> Result<Study, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Study::parse(&text, &path.display().to_string())
    }

    pub fn questionnaire(&self, id: &str) -> Option<&Questionnaire> {
        self.questionnaires.iter().find(|q| q.id == id)
    }

    pub fn condition(&self, id: &str) -> Option<&Condition> {
        self.conditions.iter().find(|c| c.id == id)
    }

    /// The item `questionnaire.item`.
    pub fn item(&self, reference: &str) -> Option<(&Questionnaire, &Item)> {
        let (q, i) = reference.split_once('.')?;
        let q = self.questionnaire(q)?;
        Some((q, q.items.iter().find(|it| it.id == i)?))
    }

    /// Every subscale, with its items (`questionnaire.item`), in file order.
    pub fn subscales(&self) -> Vec<(String, Vec<String>)> {
        let mut out: Vec<(String, Vec<String>)> = Vec::new();
        for q in &self.questionnaires {
            for it in &q.items {
                if let ItemKind::Rating { subscale, .. } = &it.kind {
                    let r = format!("{}.{}", q.id, it.id);
                    match out.iter_mut().find(|(s, _)| s == subscale) {
                        Some((_, v)) => v.push(r),
                        None => out.push((subscale.clone(), vec![r])),
                    }
                }
            }
        }
        out
    }

    /// The forced choices, by id.
    pub fn choices(&self) -> Vec<&ChoiceStep> {
        fn walk<'a>(steps: &'a [Step], out: &mut Vec<&'a ChoiceStep>) {
            for s in steps {
                match s {
                    Step::Choice(c) => out.push(c),
                    Step::Trials(inner) => walk(inner, out),
                    _ => {}
                }
            }
        }
        let mut out = Vec::new();
        walk(&self.steps, &mut out);
        out
    }

    /// A choice's options (the conditions' labels when the file gives none).
    pub fn options(&self, c: &ChoiceStep) -> Vec<String> {
        if c.options.is_empty() {
            self.conditions.iter().map(|c| c.label.clone()).collect()
        } else {
            c.options.clone()
        }
    }

    /// The questionnaires answered once per condition.
    pub fn per_trial(&self) -> BTreeSet<String> {
        let mut out = BTreeSet::new();
        for s in &self.steps {
            if let Step::Trials(inner) = s {
                for s in inner {
                    if let Step::Questionnaire(q) = s {
                        out.insert(q.clone());
                    }
                }
            }
        }
        out
    }

    fn check(&self, source: &str) -> Result<(), StudyError> {
        for (name, s) in &self.scales {
            if s.max <= s.min {
                return Err(bad(
                    source,
                    format!("scales.{name}"),
                    "max must be above min",
                ));
            }
            let points = (s.max - s.min + 1) as usize;
            if !s.labels.is_empty() && s.labels.len() != points {
                return Err(bad(
                    source,
                    format!("scales.{name}.labels"),
                    format!("{} labels for {points} points", s.labels.len()),
                ));
            }
        }
        self.check_conditions(source)?;
        unique(
            self.questionnaires.iter().map(|q| q.id.as_str()),
            source,
            "questionnaires",
        )?;
        for q in &self.questionnaires {
            unique(
                q.items.iter().map(|i| i.id.as_str()),
                source,
                &format!("questionnaires.{}", q.id),
            )?;
        }
        for (name, d) in &self.derive {
            if self.item(&d.from).is_none() {
                return Err(bad(
                    source,
                    format!("derive.{name}.from"),
                    format!("no item {} (questionnaire.item)", d.from),
                ));
            }
        }
        self.check_steps(&self.steps, false, source, "steps")?;
        unique(
            self.choices().iter().map(|c| c.id.as_str()),
            source,
            "steps (choice ids)",
        )?;
        for (name, r) in &self.variables {
            if self.item(r).is_none() {
                return Err(bad(
                    source,
                    format!("variables.{name}"),
                    format!("no item {r} (questionnaire.item)"),
                ));
            }
        }
        self.check_analysis(source)
    }

    fn check_conditions(&self, source: &str) -> Result<(), StudyError> {
        if self.conditions.is_empty() {
            return Err(bad(
                source,
                "conditions",
                "a study needs at least one condition",
            ));
        }
        unique(
            self.conditions.iter().map(|c| c.id.as_str()),
            source,
            "conditions",
        )?;
        for c in &self.conditions {
            if let Some(by) = &c.speech_by {
                if !self.derive.contains_key(by) {
                    return Err(bad(
                        source,
                        format!("conditions.{}.speech_by", c.id),
                        format!("no derived variable {by}"),
                    ));
                }
            }
            if let Some(Speech::By(m)) = &c.speech {
                if c.speech_by.is_none() || !m.contains_key("default") {
                    return Err(bad(
                        source,
                        format!("conditions.{}.speech", c.id),
                        "a speech per value needs speech_by and a `default` text",
                    ));
                }
            }
        }
        Ok(())
    }

    fn check_steps(
        &self,
        steps: &[Step],
        in_trials: bool,
        source: &str,
        place: &str,
    ) -> Result<(), StudyError> {
        for (k, s) in steps.iter().enumerate() {
            let here = format!("{place}[{k}]");
            match s {
                Step::Questionnaire(q) if self.questionnaire(q).is_none() => {
                    return Err(bad(source, here, format!("no questionnaire {q}")))
                }
                Step::Say(_) | Step::Task(_) if !in_trials => {
                    return Err(bad(
                        source,
                        here,
                        "say and task steps belong inside `trials` (they are done per condition)",
                    ))
                }
                Step::Say(_) => {
                    if let Some(c) = self.conditions.iter().find(|c| c.speech.is_none()) {
                        return Err(bad(
                            source,
                            here,
                            format!("condition {} has no speech", c.id),
                        ));
                    }
                }
                Step::Task(_) => {
                    if let Some(c) = self.conditions.iter().find(|c| c.scenario.is_none()) {
                        return Err(bad(
                            source,
                            here,
                            format!("condition {} has no scenario", c.id),
                        ));
                    }
                }
                Step::Choice(c) if self.options(c).len() < 2 => {
                    return Err(bad(source, here, "a choice needs two options or more"))
                }
                Step::Trials(_) if in_trials => {
                    return Err(bad(source, here, "trials cannot hold trials"))
                }
                Step::Trials(inner) => self.check_steps(inner, true, source, &here)?,
                _ => {}
            }
        }
        Ok(())
    }

    fn check_analysis(&self, source: &str) -> Result<(), StudyError> {
        let a = &self.analysis;
        let numeric = a
            .one_sample
            .iter()
            .chain(a.correlations.iter())
            .chain(a.paired.iter().flatten())
            .chain(a.scatter.iter().flatten());
        for v in numeric {
            crate::analysis::Variable::resolve(self, v)
                .map_err(|reason| bad(source, "analysis", reason))?;
        }
        for c in a.counts.iter().chain(a.agree.iter().flatten()) {
            if self.answer_options(c).is_none() {
                return Err(bad(
                    source,
                    "analysis",
                    format!("{c} is neither a choice nor a questionnaire item"),
                ));
            }
        }
        Ok(())
    }

    /// Where a counted answer is stored (questionnaire, item) and its possible values.
    pub fn answer_options(&self, name: &str) -> Option<(String, String, Vec<String>)> {
        if let Some(c) = self.choices().into_iter().find(|c| c.id == name) {
            return Some((CHOICE.into(), c.id.clone(), self.options(c)));
        }
        let (q, it) = self.item(name)?;
        let values = match &it.kind {
            ItemKind::Choice { options } => options.clone(),
            ItemKind::Rating { scale, .. } => {
                let s = &self.scales[scale];
                (s.min..=s.max).map(|v| v.to_string()).collect()
            }
            _ => return None,
        };
        Some((q.id.clone(), it.id.clone(), values))
    }
}

/// The questionnaire name under which forced choices are stored.
pub const CHOICE: &str = "choice";

fn unique<'a>(
    ids: impl Iterator<Item = &'a str>,
    source: &str,
    place: &str,
) -> Result<(), StudyError> {
    let mut seen = BTreeSet::new();
    for id in ids {
        if id.is_empty() || id.contains(['.', '@']) {
            return Err(bad(
                source,
                place,
                format!("id \"{id}\" must be non-empty, without '.' or '@'"),
            ));
        }
        if !seen.insert(id) {
            return Err(bad(source, place, format!("id {id} is used twice")));
        }
    }
    Ok(())
}

fn questionnaire(
    q: RawQuestionnaire,
    scales: &BTreeMap<String, Scale>,
    source: &str,
) -> Result<Questionnaire, StudyError> {
    if q.id == CHOICE || q.id == "run" {
        return Err(bad(
            source,
            format!("questionnaires.{}", q.id),
            "this id is reserved",
        ));
    }
    let items = q
        .items
        .into_iter()
        .map(|it| item(it, scales, source, &q.id))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Questionnaire {
        title: if q.title.is_empty() {
            q.id.clone()
        } else {
            q.title
        },
        id: q.id,
        items,
    })
}

fn item(
    it: RawItem,
    scales: &BTreeMap<String, Scale>,
    source: &str,
    q: &str,
) -> Result<Item, StudyError> {
    let place = format!("questionnaires.{q}.{}", it.id);
    let kinds = [
        it.scale.is_some(),
        it.choice.is_some(),
        it.number.is_some(),
        it.free_text,
    ];
    if kinds.iter().filter(|k| **k).count() != 1 {
        return Err(bad(
            source,
            place,
            "an item has exactly one of scale, choice, number or free_text",
        ));
    }
    if it.subscale.is_some() && it.scale.is_none() {
        return Err(bad(source, place, "only a rated question has a subscale"));
    }
    let kind = if let Some(scale) = it.scale {
        if !scales.contains_key(&scale) {
            return Err(bad(source, place, format!("unknown scale {scale}")));
        }
        let Some(subscale) = it.subscale else {
            return Err(bad(
                source,
                place,
                "a rated question needs a subscale (what it measures)",
            ));
        };
        ItemKind::Rating {
            scale,
            subscale,
            reverse: it.reverse,
        }
    } else if let Some(options) = it.choice {
        if options.len() < 2 {
            return Err(bad(source, place, "a choice needs two options or more"));
        }
        ItemKind::Choice { options }
    } else if let Some([min, max]) = it.number {
        ItemKind::Number { min, max }
    } else {
        ItemKind::Text
    };
    Ok(Item {
        id: it.id,
        text: it.text,
        kind,
    })
}

impl Item {
    /// Check an answer; the stored text and, for a rating or number, its value.
    pub fn check(&self, study: &Study, answer: &str) -> Result<(String, Option<f64>), String> {
        let a = answer.trim();
        match &self.kind {
            ItemKind::Rating { scale, .. } => {
                let s = &study.scales[scale];
                match a.parse::<i64>() {
                    Ok(v) if (s.min..=s.max).contains(&v) => Ok((v.to_string(), Some(v as f64))),
                    _ => Err(format!(
                        "\"{a}\" is not a rating from {} to {}",
                        s.min, s.max
                    )),
                }
            }
            ItemKind::Choice { options } => match options.iter().find(|o| o.as_str() == a) {
                Some(o) => Ok((o.clone(), None)),
                None => Err(format!("\"{a}\" is not one of: {}", options.join(", "))),
            },
            ItemKind::Number { min, max } => match a.parse::<f64>() {
                Ok(v) if v.is_finite() && (*min..=*max).contains(&v) => {
                    Ok((a.to_string(), Some(v)))
                }
                _ => Err(format!("\"{a}\" is not a number from {min} to {max}")),
            },
            ItemKind::Text if a.is_empty() => Err("the answer is empty".into()),
            ItemKind::Text => Ok((a.to_string(), None)),
        }
    }

    /// A rating as it counts toward its subscale (reverse-scored items turned round).
    pub fn scored(&self, study: &Study, value: f64) -> f64 {
        match &self.kind {
            ItemKind::Rating {
                scale,
                reverse: true,
                ..
            } => {
                let s = &study.scales[scale];
                (s.max + s.min) as f64 - value
            }
            _ => value,
        }
    }
}

/// The conditions' order for the participant enrolled `position`-th (0-based): indices into
/// `conditions`.
pub fn order_for(study: &Study, position: usize) -> Vec<usize> {
    let n = study.conditions.len();
    match study.order {
        Order::Fixed => (0..n).collect(),
        Order::Counterbalanced => {
            // Balanced Latin square (Williams design): row r is r, r+1, r-1, r+2, r-2, ...
            let r = position % n;
            (0..n)
                .map(|j| {
                    let off = if j % 2 == 1 {
                        j.div_ceil(2) as i64
                    } else {
                        -((j / 2) as i64)
                    };
                    (r as i64 + off).rem_euclid(n as i64) as usize
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINI: &str = r#"
study: mini
scales: { likert5: { min: 1, max: 5 } }
conditions:
  - { id: a, label: A, speech: "hello {topic}", speech_by: topic }
  - { id: b, label: B, speech: bread }
derive:
  topic: { from: pre.origin, map: { Europe: Pirozhki }, otherwise: Ice Cream }
questionnaires:
  - id: pre
    items:
      - { id: origin, text: Origin?, choice: [Europe, Other] }
  - id: post
    items:
      - { id: similar, text: The Robot was similar to me, scale: likert5, subscale: Homophily }
      - { id: wary, text: I am wary of the Robot, scale: likert5, subscale: Trust, reverse: true }
steps:
  - consent: ok?
  - questionnaire: pre
  - trials: [ { say: listen } ]
  - choice: { id: chosen, text: Which robot? }
  - questionnaire: post
analysis:
  one_sample: [Homophily]
  correlations: [Homophily, Trust]
  counts: [chosen]
"#;

    #[test]
    fn a_small_study_parses_with_its_subscales_and_choices() {
        let s = Study::parse(MINI, "mini.yaml").expect("parses");
        assert_eq!(
            s.subscales(),
            vec![
                ("Homophily".to_string(), vec!["post.similar".to_string()]),
                ("Trust".to_string(), vec!["post.wary".to_string()])
            ]
        );
        assert_eq!(s.options(s.choices()[0]), vec!["A", "B"]);
        let (_, wary) = s.item("post.wary").expect("item");
        assert_eq!(wary.scored(&s, 2.0), 4.0);
    }

    fn err_of(text: &str) -> String {
        Study::parse(text, "s.yaml")
            .expect_err("must be refused")
            .to_string()
    }

    #[test]
    fn an_unknown_scale_is_named_with_its_item() {
        let e = err_of(&MINI.replace(
            "scale: likert5, subscale: Homophily",
            "scale: likert7, subscale: Homophily",
        ));
        assert!(
            e.contains("questionnaires.post.similar") && e.contains("unknown scale likert7"),
            "{e}"
        );
    }

    #[test]
    fn a_rated_question_without_a_subscale_is_refused() {
        let e = err_of(&MINI.replace(", subscale: Homophily", ""));
        assert!(
            e.contains("questionnaires.post.similar") && e.contains("needs a subscale"),
            "{e}"
        );
    }

    #[test]
    fn an_analysis_of_an_unknown_variable_is_refused() {
        let e = err_of(&MINI.replace("one_sample: [Homophily]", "one_sample: [Homophilly]"));
        assert!(e.contains("Homophilly"), "{e}");
    }

    #[test]
    fn answers_out_of_range_are_refused_with_the_range() {
        let s = Study::parse(MINI, "mini.yaml").expect("parses");
        let (_, it) = s.item("post.similar").expect("item");
        assert_eq!(
            it.check(&s, " 4 ").expect("in range"),
            ("4".into(), Some(4.0))
        );
        let e = it.check(&s, "6").expect_err("out of range");
        assert!(e.contains("from 1 to 5"), "{e}");
        let (_, origin) = s.item("pre.origin").expect("item");
        assert!(origin.check(&s, "Mars").is_err());
    }

    #[test]
    fn counterbalanced_orders_put_each_condition_first_equally_often() {
        let text = MINI.replace("study: mini", "study: mini\norder: counterbalanced");
        let s = Study::parse(&text, "mini.yaml").expect("parses");
        assert_eq!(order_for(&s, 0), vec![0, 1]);
        assert_eq!(order_for(&s, 1), vec![1, 0]);
        assert_eq!(order_for(&s, 2), vec![0, 1]);
    }
}
