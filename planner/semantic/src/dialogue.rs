//! Multi-turn refinement (seed 7.5, future work): after choosing a skill the robot confirms it
//! and asks about its optional parts, then runs the tree the answers leave.
//!
//! The questions come from the tree, not from per-skill strings:
//! 1. "Do you want {skill}?" — no: the skill is declined.
//! 2. In tree order: each behavior child of an AND is optional ("Do you want sugar in your
//!    tea?" — no drops it); each OR offers its alternatives one by one ("Do you want meat in
//!    your sandwich?" — yes picks it, no moves on; the last one left is taken without asking,
//!    and an answer that names an alternative picks that one).
//!
//! Objects the skill is named for, and the object that won the choice, are never offered for
//! dropping, and an AND always keeps one child. An answer that is neither yes nor no gets one
//! re-ask; a second one takes the default, which keeps the part (and leaves an OR open).

use teamtree_tree::{Goal, Node, NodeKind};

use crate::skills::{object_class, Skill};
use crate::tagger::tokenize;

/// A yes/no reading of an answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    Yes,
    No,
    Unknown,
}

/// Classify a spoken answer as yes, no, or neither (mixed answers are neither).
pub fn classify_answer(text: &str) -> Answer {
    let tokens = tokenize(text);
    let joined = format!(" {} ", tokens.join(" "));
    const YES_PHRASES: [&str; 7] = [
        " why not ",
        " of course ",
        " no problem ",
        " go ahead ",
        " i do ",
        " i would ",
        " that would be ",
    ];
    if YES_PHRASES.iter().any(|p| joined.contains(p)) && !joined.contains(" don't ") {
        return Answer::Yes;
    }
    const NO: [&str; 13] = [
        "no", "nope", "nah", "not", "don't", "never", "negative", "without", "n't", "none",
        "neither", "skip", "nothing",
    ];
    const YES: [&str; 16] = [
        "yes",
        "yeah",
        "yep",
        "yup",
        "sure",
        "ok",
        "okay",
        "please",
        "definitely",
        "absolutely",
        "certainly",
        "correct",
        "right",
        "affirmative",
        "aye",
        "y",
    ];
    let no = tokens
        .iter()
        .any(|t| NO.contains(&t.as_str()) || t.ends_with("n't"))
        || tokens == ["n"];
    let yes = tokens.iter().any(|t| YES.contains(&t.as_str()));
    match (yes, no) {
        (true, false) => Answer::Yes,
        (false, true) => Answer::No,
        // "yes please" is yes; "no please" reads as no.
        (true, true) if tokens.first().is_some_and(|t| NO.contains(&t.as_str())) => Answer::No,
        _ => Answer::Unknown,
    }
}

/// What the dialogue decided.
#[derive(Debug, Clone, PartialEq)]
pub enum DialogueOutcome {
    /// Run this tree. `dropped`: optional objects left out; `chosen`: OR alternatives picked.
    Run {
        tree: Node,
        dropped: Vec<String>,
        chosen: Vec<String>,
    },
    /// The person did not want the skill.
    Declined,
}

/// The robot's next line.
#[derive(Debug, Clone, PartialEq)]
pub enum Turn {
    Ask(String),
    Done(DialogueOutcome),
}

#[derive(Debug, Clone, PartialEq)]
enum Step {
    Confirm,
    /// A behavior child of an AND (its path) that may be dropped.
    Optional {
        path: Vec<usize>,
        object: String,
    },
    /// Alternative `child` of the OR at `path`.
    Alternative {
        path: Vec<usize>,
        child: usize,
        label: String,
    },
}

/// The refinement dialogue as a pure state machine: [`RefineDialogue::question`], then
/// [`RefineDialogue::answer`] until it returns [`Turn::Done`].
#[derive(Debug, Clone)]
pub struct RefineDialogue {
    tree: Node,
    offer: String,
    noun: String,
    steps: Vec<Step>,
    at: usize,
    reasked: bool,
    confirmed: bool,
    asked_refinement: bool,
    dropped: Vec<Vec<usize>>,
    /// OR path -> chosen child; `None`: left open.
    choices: Vec<(Vec<usize>, Option<usize>)>,
    current: Option<String>,
    outcome: Option<DialogueOutcome>,
}

fn node_at<'a>(root: &'a Node, path: &[usize]) -> Option<&'a Node> {
    path.iter().try_fold(root, |n, i| n.children().get(*i))
}

fn label(node: &Node) -> String {
    let mut objs: Vec<String> = Vec::new();
    for b in node.behaviors() {
        let c = object_class(&b.object);
        if !objs.contains(&c) {
            objs.push(c);
        }
    }
    objs.join(" and ")
}

fn plan(node: &Node, path: &mut Vec<usize>, keep: &[String], steps: &mut Vec<Step>) {
    if let NodeKind::Goal { goal, children } = &node.kind {
        if *goal == Goal::Or {
            let asked = children.len().saturating_sub(1);
            for (child, alternative) in children.iter().enumerate().take(asked) {
                steps.push(Step::Alternative {
                    path: path.clone(),
                    child,
                    label: label(alternative),
                });
            }
        }
        for (i, c) in children.iter().enumerate() {
            path.push(i);
            if let (Goal::And, Some(b)) = (goal, c.as_behavior()) {
                let object = object_class(&b.object);
                if !keep.contains(&object) {
                    steps.push(Step::Optional {
                        path: path.clone(),
                        object,
                    });
                }
            }
            plan(c, path, keep, steps);
            path.pop();
        }
    }
}

fn strip_article(s: &str) -> &str {
    for a in ["a ", "an ", "some ", "the "] {
        if let Some(rest) = s.strip_prefix(a) {
            return rest;
        }
    }
    s
}

impl RefineDialogue {
    /// A dialogue about running `tree` (the skill's tree, or the part of it that can run);
    /// `keep` lists further objects never to offer for dropping (the winning object).
    pub fn new(skill: &Skill, tree: &Node, keep: &[String]) -> RefineDialogue {
        let offer = skill.display().to_string();
        let noun = strip_article(&offer).to_string();
        let mut keep: Vec<String> = keep.iter().map(|k| object_class(k)).collect();
        for w in skill.words.iter().chain(std::iter::once(&skill.name)) {
            for t in tokenize(w) {
                keep.push(t);
            }
        }
        let mut steps = vec![Step::Confirm];
        plan(tree, &mut Vec::new(), &keep, &mut steps);
        let mut d = RefineDialogue {
            tree: tree.clone(),
            offer,
            noun,
            steps,
            at: 0,
            reasked: false,
            confirmed: false,
            asked_refinement: false,
            dropped: Vec::new(),
            choices: Vec::new(),
            current: None,
            outcome: None,
        };
        d.advance();
        d
    }

    /// The question waiting for an answer; `None` once the dialogue is done.
    pub fn question(&self) -> Option<&str> {
        self.current.as_deref()
    }

    /// The outcome, once done.
    pub fn outcome(&self) -> Option<&DialogueOutcome> {
        self.outcome.as_ref()
    }

    /// The current turn: the question, or the outcome.
    pub fn turn(&self) -> Turn {
        match (&self.current, &self.outcome) {
            (Some(q), _) => Turn::Ask(q.clone()),
            (None, Some(o)) => Turn::Done(o.clone()),
            (None, None) => Turn::Done(DialogueOutcome::Declined),
        }
    }

    /// Take the answer to the current question and move on.
    pub fn answer(&mut self, text: &str) -> Turn {
        let Some(step) = self.steps.get(self.at).cloned() else {
            return self.turn();
        };
        if self.outcome.is_some() {
            return self.turn();
        }
        let mut verdict = classify_answer(text);
        // An answer that names one OR alternative picks it.
        if let Step::Alternative { path, .. } = &step {
            if let Some(or) = node_at(&self.tree, path) {
                let words = tokenize(text);
                let named: Vec<usize> = (0..or.children().len())
                    .filter(|c| {
                        or.children()[*c]
                            .behaviors()
                            .iter()
                            .any(|b| words.contains(&object_class(&b.object)))
                    })
                    .collect();
                if let [c] = named.as_slice() {
                    self.decide_or(path, Some(*c));
                    self.reasked = false;
                    self.at += 1;
                    self.advance();
                    return self.turn();
                }
            }
        }
        if verdict == Answer::Unknown && !self.reasked {
            self.reasked = true;
            self.current = self.current.take().map(|q| {
                format!(
                    "Sorry, please answer yes or no. {}",
                    q.trim_start_matches("Perfect! ")
                )
            });
            return self.turn();
        }
        let defaulted = verdict == Answer::Unknown;
        if defaulted {
            verdict = Answer::Yes; // the default keeps the part
        }
        self.reasked = false;
        match (&step, verdict) {
            (Step::Confirm, Answer::No) => {
                self.current = None;
                self.outcome = Some(DialogueOutcome::Declined);
                return self.turn();
            }
            (Step::Confirm, _) => self.confirmed = !defaulted,
            (Step::Optional { path, .. }, Answer::No) => self.dropped.push(path.clone()),
            (Step::Optional { .. }, _) => {}
            (Step::Alternative { path, child, .. }, Answer::Yes) => {
                self.decide_or(path, if defaulted { None } else { Some(*child) })
            }
            (Step::Alternative { path, child, .. }, _) => {
                let n = node_at(&self.tree, path).map_or(0, |n| n.children().len());
                if child + 2 == n {
                    self.decide_or(path, Some(n - 1)); // the last one left
                }
            }
        }
        self.at += 1;
        self.advance();
        self.turn()
    }

    fn decide_or(&mut self, path: &[usize], child: Option<usize>) {
        if !self.choices.iter().any(|(p, _)| p == path) {
            self.choices.push((path.to_vec(), child));
        }
    }

    /// Whether a step is still worth asking, given the answers so far.
    fn relevant(&self, step: &Step) -> bool {
        // Inside an OR alternative that was not chosen: moot.
        let under_other_choice = |path: &[usize]| {
            self.choices.iter().any(|(or, c)| {
                path.len() > or.len()
                    && path.starts_with(or)
                    && c.is_some_and(|c| path[or.len()] != c)
            })
        };
        match step {
            Step::Confirm => true,
            Step::Optional { path, .. } => {
                if under_other_choice(path) {
                    return false;
                }
                // Never empty an AND.
                let (parent, _) = path.split_at(path.len() - 1);
                let siblings = node_at(&self.tree, parent).map_or(0, |n| n.children().len());
                let dropped_here = self
                    .dropped
                    .iter()
                    .filter(|d| d.len() == path.len() && d.starts_with(parent))
                    .count();
                siblings > dropped_here + 1
            }
            Step::Alternative { path, .. } => {
                !under_other_choice(path) && !self.choices.iter().any(|(p, _)| p == path)
            }
        }
    }

    fn advance(&mut self) {
        while let Some(step) = self.steps.get(self.at) {
            if self.relevant(step) {
                let q = match step {
                    Step::Confirm => format!("Do you want {}?", self.offer),
                    Step::Optional { object: o, .. } | Step::Alternative { label: o, .. } => {
                        format!("Do you want {o} in your {}?", self.noun)
                    }
                };
                let first_refinement = !matches!(step, Step::Confirm) && !self.asked_refinement;
                if !matches!(step, Step::Confirm) {
                    self.asked_refinement = true;
                }
                self.current = Some(if first_refinement && self.confirmed {
                    format!("Perfect! {q}")
                } else {
                    q
                });
                return;
            }
            self.at += 1;
        }
        self.current = None;
        let mut dropped: Vec<String> = Vec::new();
        for p in &self.dropped {
            if let Some(b) = node_at(&self.tree, p).and_then(Node::as_behavior) {
                dropped.push(object_class(&b.object));
            }
        }
        let mut chosen = Vec::new();
        for (p, c) in &self.choices {
            if let Some(n) =
                c.and_then(|c| node_at(&self.tree, p).and_then(|or| or.children().get(c)))
            {
                chosen.push(label(n));
            }
        }
        let tree = self
            .build(&self.tree, &mut Vec::new())
            .unwrap_or_else(|| self.tree.clone());
        self.outcome = Some(DialogueOutcome::Run {
            tree,
            dropped,
            chosen,
        });
    }

    fn build(&self, node: &Node, path: &mut Vec<usize>) -> Option<Node> {
        match &node.kind {
            NodeKind::Behavior(_) => (!self.dropped.contains(path)).then(|| node.clone()),
            NodeKind::Goal { goal, children } => {
                if let Some((_, Some(c))) = self.choices.iter().find(|(p, _)| p == path) {
                    path.push(*c);
                    let out = children.get(*c).and_then(|ch| self.build(ch, path));
                    path.pop();
                    return out;
                }
                let mut kept = Vec::new();
                for (i, c) in children.iter().enumerate() {
                    path.push(i);
                    if let Some(k) = self.build(c, path) {
                        kept.push(k);
                    }
                    path.pop();
                }
                match kept.len() {
                    0 => None,
                    1 if *goal != Goal::Skill => kept.pop(),
                    _ => Some(Node {
                        kind: NodeKind::Goal {
                            goal: *goal,
                            children: kept,
                        },
                        pos: node.pos,
                    }),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skills::SkillSet;

    fn skills() -> SkillSet {
        SkillSet::from_yaml(include_str!("../../../examples/skills.yaml"), "skills.yaml").unwrap()
    }

    #[test]
    fn classifies_answers() {
        for y in [
            "Yes",
            "yeah!",
            "Sure",
            "yes please",
            "OK",
            "of course",
            "why not",
            "yep",
            "I do",
        ] {
            assert_eq!(classify_answer(y), Answer::Yes, "{y}");
        }
        for n in [
            "No",
            "nope",
            "nah",
            "no thanks",
            "I don't",
            "not really",
            "No, please",
            "never",
        ] {
            assert_eq!(classify_answer(n), Answer::No, "{n}");
        }
        for u in ["", "banana", "maybe", "yes and no"] {
            assert_eq!(classify_answer(u), Answer::Unknown, "{u}");
        }
    }

    #[test]
    fn tea_without_sugar() {
        let set = skills();
        let tea = &set.skills[0];
        let mut d = RefineDialogue::new(tea, &tea.tree, &["tea".to_string()]);
        assert_eq!(d.question(), Some("Do you want tea?"));
        assert_eq!(
            d.answer("Yes"),
            Turn::Ask("Perfect! Do you want sugar in your tea?".to_string())
        );
        let Turn::Done(DialogueOutcome::Run {
            tree,
            dropped,
            chosen,
        }) = d.answer("No")
        else {
            panic!("not done")
        };
        assert_eq!(tree.to_string(), "((PLACE cup)THEN(PLACE tea))");
        assert_eq!(dropped, vec!["sugar"]);
        assert!(chosen.is_empty());
        assert_eq!(d.question(), None);
        // Answers after the end change nothing.
        assert!(matches!(
            d.answer("yes"),
            Turn::Done(DialogueOutcome::Run { .. })
        ));
    }

    #[test]
    fn tea_with_sugar_keeps_the_tree() {
        let set = skills();
        let tea = &set.skills[0];
        let mut d = RefineDialogue::new(tea, &tea.tree, &[]);
        d.answer("sure");
        let Turn::Done(DialogueOutcome::Run { tree, dropped, .. }) = d.answer("yes please") else {
            panic!("not done")
        };
        assert_eq!(tree, tea.tree);
        assert!(dropped.is_empty());
    }

    #[test]
    fn declined_skill() {
        let set = skills();
        let mut d = RefineDialogue::new(&set.skills[0], &set.skills[0].tree, &[]);
        assert_eq!(d.answer("nope"), Turn::Done(DialogueOutcome::Declined));
    }

    #[test]
    fn unclear_answers_get_one_reask_then_keep_the_part() {
        let set = skills();
        let tea = &set.skills[0];
        let mut d = RefineDialogue::new(tea, &tea.tree, &[]);
        d.answer("yes");
        let Turn::Ask(q) = d.answer("hmm") else {
            panic!("no re-ask")
        };
        assert_eq!(
            q,
            "Sorry, please answer yes or no. Do you want sugar in your tea?"
        );
        let Turn::Done(DialogueOutcome::Run { tree, dropped, .. }) = d.answer("banana") else {
            panic!("not done")
        };
        assert_eq!(tree, tea.tree);
        assert!(dropped.is_empty());
    }

    #[test]
    fn sandwich_alternatives() {
        let set = skills();
        let s = &set.skills[1];
        let mut d = RefineDialogue::new(s, &s.tree, &[]);
        assert_eq!(d.question(), Some("Do you want a sandwich?"));
        assert_eq!(
            d.answer("yes"),
            Turn::Ask("Perfect! Do you want meat in your sandwich?".to_string())
        );
        let Turn::Done(DialogueOutcome::Run { tree, chosen, .. }) = d.answer("no") else {
            panic!("not done")
        };
        assert_eq!(
            tree.to_string(),
            "((PLACE bread1)THEN(PLACE lettuce)THEN(PLACE bread2))"
        );
        assert_eq!(chosen, vec!["lettuce"]);

        let mut d = RefineDialogue::new(s, &s.tree, &[]);
        d.answer("yes");
        let Turn::Done(DialogueOutcome::Run { tree, .. }) = d.answer("lettuce please") else {
            panic!("not done")
        };
        assert_eq!(
            tree.to_string(),
            "((PLACE bread1)THEN(PLACE lettuce)THEN(PLACE bread2))"
        );
    }

    #[test]
    fn an_and_is_never_emptied() {
        let set = SkillSet::from_yaml(
            "skills:\n  - name: snack\n    tree: \"((PLACE apple)AND(PLACE pear))\"\n",
            "m",
        )
        .unwrap();
        let s = &set.skills[0];
        let mut d = RefineDialogue::new(s, &s.tree, &[]);
        d.answer("yes");
        assert_eq!(
            d.question(),
            Some("Perfect! Do you want apple in your snack?")
        );
        let Turn::Done(DialogueOutcome::Run { tree, .. }) = d.answer("no") else {
            panic!("pear was offered too")
        };
        assert_eq!(tree.to_string(), "(PLACE pear)");
    }
}
