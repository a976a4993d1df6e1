//! When the demonstrations cannot tell trees apart. The learner returns the most specific tree
//! that fits them (the fewest complete sequences); this module finds the others, one change
//! away, that fit as well: a node's operator changed among THEN, AND and OR, or two
//! neighbouring children of a THEN swapped, such that the tree still accepts every good and no
//! bad demonstration. For the nearest of them (the fewest sequences more or less) it picks the
//! question that separates the two: one sequence that one tree accepts and the other does not.
//! Asked as "May I also do it in this order: ...?", a "yes" makes the sequence a good
//! demonstration and a "no" a bad one, and learning again rules out one of the two trees (the
//! seed's confirm step, made informative).
//!
//! [`alternatives`] counts the trees one change away; [`alternatives_within`] those up to a
//! number of changes (two changes of a tree of n objects are some (3n)^2 trees, so a few
//! changes is what can be searched; trees further off that also fit are not counted).
//!
//! A good demonstration can also be a mistake (a person swaps two steps): [`suspect`] finds
//! the one without which the others fit a much narrower tree that rejects it, so the robot can
//! ask whether it was meant.

use std::collections::BTreeSet;

use teamtree_tree::Goal;

use crate::demos::Demos;
use crate::language::{same_language_expr, Expr};
use crate::Rng;

/// Sequences drawn from each tree when a language is too large to list.
const SAMPLES: usize = 4000;
/// Largest language listed in full.
const LIST_LIMIT: u128 = 100_000;

/// Most trees [`alternatives_within`] looks at (beyond it, the nearest changes are kept).
pub const SEARCH_LIMIT: usize = 50_000;

/// A tree that fits the demonstrations as well as the learned one.
#[derive(Debug, Clone, PartialEq)]
pub struct Alternative {
    pub tree: Expr,
    /// Its complete sequences.
    pub sequences: u128,
    /// How many changes from the learned tree (1 = one operator changed or one swap).
    pub changes: usize,
}

/// A sequence that tells the learned tree from an alternative.
#[derive(Debug, Clone, PartialEq)]
pub struct Question {
    pub sequence: Vec<u8>,
    /// The learned tree accepts it (else the alternative does).
    pub learned_accepts: bool,
    pub alternative: Expr,
}

/// Accepts every good demonstration and no bad one, as the learner scores them (a bad one
/// broken off part way counts as accepted when it is a prefix).
fn fits(t: &Expr, demos: &Demos) -> bool {
    demos.score(t) == (demos.good.len(), 0)
}

/// Every tree one change away from `t`.
fn neighbours(t: &Expr) -> Vec<Expr> {
    let Expr::Op(g, cs) = t else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for other in [Goal::Then, Goal::And, Goal::Or] {
        if other != *g {
            out.push(Expr::Op(other, cs.clone()));
        }
    }
    if *g == Goal::Then {
        for i in 0..cs.len().saturating_sub(1) {
            let mut swapped = cs.clone();
            swapped.swap(i, i + 1);
            out.push(Expr::Op(*g, swapped));
        }
    }
    for (i, c) in cs.iter().enumerate() {
        for n in neighbours(c) {
            let mut changed = cs.clone();
            changed[i] = n;
            out.push(Expr::Op(*g, changed));
        }
    }
    out
}

/// The trees one change away from `learned` that fit `demos` with another language, nearest
/// (fewest sequences apart) first; one per language.
pub fn alternatives(learned: &Expr, demos: &Demos) -> Vec<Alternative> {
    alternatives_within(learned, demos, 1)
}

/// The trees up to `changes` changes from `learned` that fit `demos` with another language
/// (and with none of the nearer ones'): fewest changes first, then fewest sequences apart.
/// Breadth first over [`neighbours`], each tree once, at most [`SEARCH_LIMIT`] trees.
pub fn alternatives_within(learned: &Expr, demos: &Demos, changes: usize) -> Vec<Alternative> {
    let base = learned.count();
    let mut seen: BTreeSet<Expr> = BTreeSet::from([learned.canonical()]);
    let mut level = vec![learned.clone()];
    let mut out: Vec<Alternative> = Vec::new();
    for step in 1..=changes {
        let mut next = Vec::new();
        for t in &level {
            for n in neighbours(t) {
                if seen.len() >= SEARCH_LIMIT || !seen.insert(n.canonical()) {
                    continue;
                }
                next.push(n);
            }
        }
        let mut found: Vec<Alternative> = Vec::new();
        for n in &next {
            if !fits(n, demos) || same_language_expr(n, learned) {
                continue;
            }
            let sequences = n.count();
            let known = out
                .iter()
                .chain(&found)
                .any(|a| a.sequences == sequences && same_language_expr(&a.tree, n));
            if !known {
                found.push(Alternative {
                    tree: n.clone(),
                    sequences,
                    changes: step,
                });
            }
        }
        found.sort_by_key(|a| (a.sequences.abs_diff(base), a.tree.clone()));
        out.extend(found);
        level = next;
    }
    out
}

/// A sequence of `a` that `b` does not accept, or `None` if none is found (listed in full up
/// to [`LIST_LIMIT`] sequences, else among [`SAMPLES`] drawn ones).
fn one_not_in(a: &Expr, b: &Expr) -> Option<Vec<u8>> {
    let candidates = match a.enumerate(LIST_LIMIT) {
        Some(all) => all,
        None => a.sample(SAMPLES, &mut Rng::new(1)),
    };
    candidates.into_iter().find(|s| !b.accepts(s))
}

/// How far [`question`] looks for a tree to tell the learned one from.
pub const QUESTION_CHANGES: usize = 2;

/// The question that separates `learned` from its nearest alternative (within
/// [`QUESTION_CHANGES`] changes, the fewest changes first), if any fits.
pub fn question(learned: &Expr, demos: &Demos) -> Option<Question> {
    question_among(
        learned,
        &alternatives_within(learned, demos, QUESTION_CHANGES),
    )
}

/// [`question`] for alternatives already found.
pub fn question_among(learned: &Expr, alternatives: &[Alternative]) -> Option<Question> {
    alternatives.iter().find_map(|alt| {
        if let Some(sequence) = one_not_in(&alt.tree, learned) {
            return Some(Question {
                sequence,
                learned_accepts: false,
                alternative: alt.tree.clone(),
            });
        }
        one_not_in(learned, &alt.tree).map(|sequence| Question {
            sequence,
            learned_accepts: true,
            alternative: alt.tree.clone(),
        })
    })
}

/// A good demonstration that looks like a mistake: without it the demonstrations fit a much
/// narrower tree, one that rejects it (and every bad one).
#[derive(Debug, Clone, PartialEq)]
pub struct Suspect {
    /// Its index among the good demonstrations.
    pub index: usize,
    /// What the learner makes of the others.
    pub without: Expr,
    /// How many times fewer complete sequences that tree has.
    pub narrower: f64,
}

/// How much narrower a tree without one demonstration must be before that demonstration is a
/// suspect (a person asked about it can still say it was right).
pub const SUSPECT_RATIO: f64 = 2.0;

/// The good demonstration whose removal narrows the learned tree most, at least
/// [`SUSPECT_RATIO`] times, with the rest still telling something (three good ones or more).
/// Asked again once a suspect is left out, it finds the next mistake when there was more than
/// one.
pub fn suspect(demos: &Demos) -> Option<Suspect> {
    if demos.good.len() < 3 {
        return None;
    }
    let all = crate::infer::infer(demos).count() as f64;
    let mut best: Option<Suspect> = None;
    for index in 0..demos.good.len() {
        let mut rest = demos.clone();
        let odd = rest.good.remove(index);
        let without = crate::infer::infer(&rest);
        if without.accepts(&odd) || !fits(&without, &rest) {
            continue;
        }
        let narrower = all / (without.count().max(1) as f64);
        if narrower >= SUSPECT_RATIO && best.as_ref().is_none_or(|b| narrower > b.narrower) {
            best = Some(Suspect {
                index,
                without,
                narrower,
            });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infer::infer;

    fn demos(good: &[&[&str]], bad: &[&[&str]]) -> Demos {
        let list = |x: &[&[&str]]| -> Vec<Vec<String>> {
            x.iter()
                .map(|d| d.iter().map(|s| s.to_string()).collect())
                .collect()
        };
        Demos::from_names(&list(good), &list(bad), "test").expect("demos")
    }

    #[test]
    fn one_order_seen_leaves_the_order_open_and_the_question_settles_it() {
        // a before b, seen once: THEN is the most specific tree, AND fits as well.
        let d = demos(&[&["a", "b"]], &[]);
        let learned = infer(&d);
        assert_eq!(learned.count(), 1);
        let alts = alternatives(&learned, &d);
        assert!(!alts.is_empty());
        let q = question(&learned, &d).expect("a question");
        // The alternative (AND) also allows b before a: that is what to ask.
        assert!(!q.learned_accepts);
        let b_then_a: Vec<u8> = ["b", "a"]
            .iter()
            .map(|n| d.alphabet.id(n).expect("id"))
            .collect();
        assert_eq!(q.sequence, b_then_a);
        // "Yes": a good demonstration, and the learner now takes the AND.
        let mut yes = d.clone();
        yes.good.push(q.sequence.clone());
        let again = infer(&yes);
        assert_eq!(again.count(), 2);
        // "No": a bad one, and THEN is no longer one guess among several.
        let mut no = d.clone();
        no.bad.push(q.sequence);
        let again = infer(&no);
        assert_eq!(again.count(), 1);
        assert!(alternatives(&again, &no)
            .iter()
            .all(|a| !a.tree.accepts(&b_then_a)));
    }

    #[test]
    fn a_demonstration_that_breaks_a_long_chain_is_the_suspect() {
        // a THEN b THEN c THEN d, shown four times, once with c and a swapped by mistake.
        let d = demos(
            &[
                &["a", "b", "c", "d"],
                &["a", "b", "c", "d"],
                &["c", "b", "a", "d"],
                &["a", "b", "c", "d"],
            ],
            &[],
        );
        let s = suspect(&d).expect("a suspect");
        assert_eq!(s.index, 2);
        assert_eq!(s.without.count(), 1);
        assert!(s.narrower >= SUSPECT_RATIO);
        // Each order shown twice: none (shown once, the one with b first would be asked
        // about, as the only evidence that the order is free).
        let agree = demos(&[&["a", "b"], &["b", "a"], &["a", "b"], &["b", "a"]], &[]);
        assert!(suspect(&agree).is_none());
        let once = demos(&[&["a", "b"], &["b", "a"], &["a", "b"]], &[]);
        assert_eq!(suspect(&once).map(|s| s.index), Some(1));
    }

    #[test]
    fn two_mistakes_are_found_one_after_the_other() {
        // a THEN b THEN c THEN d THEN e, shown six times: once with a and c swapped, once with
        // c and e swapped.
        let chain: &[&str] = &["a", "b", "c", "d", "e"];
        let d = demos(
            &[
                chain,
                &["c", "b", "a", "d", "e"],
                chain,
                chain,
                &["a", "b", "e", "d", "c"],
                chain,
            ],
            &[],
        );
        let mut left = d.clone();
        let mut found = Vec::new();
        while let Some(s) = suspect(&left) {
            found.push(left.good.remove(s.index));
        }
        let names = |s: &[u8]| -> Vec<&str> { s.iter().map(|o| d.alphabet.name(*o)).collect() };
        let mut found: Vec<Vec<&str>> = found.iter().map(|s| names(s)).collect();
        found.sort();
        assert_eq!(
            found,
            [vec!["a", "b", "e", "d", "c"], vec!["c", "b", "a", "d", "e"]]
        );
        assert_eq!(infer(&left).count(), 1);
    }

    #[test]
    fn trees_two_changes_away_are_counted_after_the_nearer_ones() {
        // a THEN b THEN c, seen once: one change away the THENs become ANDs or ORs (an OR no
        // longer takes all three, so it does not fit) or neighbours swap; two changes away
        // both THENs become ANDs, a language no single change reaches.
        let d = demos(&[&["a", "b", "c"]], &[]);
        let learned = infer(&d);
        assert_eq!(learned.count(), 1);
        let one = alternatives(&learned, &d);
        assert!(!one.is_empty() && one.iter().all(|a| a.changes == 1));
        let two = alternatives_within(&learned, &d, 2);
        assert_eq!(&two[..one.len()], &one[..]);
        let further: Vec<&Alternative> = two.iter().filter(|a| a.changes == 2).collect();
        assert!(!further.is_empty());
        // Every tree found fits, and no two share a language.
        for (i, a) in two.iter().enumerate() {
            assert!(fits(&a.tree, &d));
            assert!(!same_language_expr(&a.tree, &learned));
            for b in &two[..i] {
                assert!(!same_language_expr(&a.tree, &b.tree));
            }
        }
        // The three objects in any order (6 sequences) is two changes away.
        assert!(further.iter().any(|a| a.sequences == 6), "{further:?}");
        assert!(one.iter().all(|a| a.sequences < 6));
    }

    #[test]
    fn demonstrations_that_settle_everything_leave_no_question() {
        // Both orders seen and an OR ruled out by a bad demonstration of a alone.
        let d = demos(&[&["a", "b"], &["b", "a"]], &[&["a"]]);
        let learned = infer(&d);
        assert!(
            question(&learned, &d).is_none(),
            "{:?}",
            alternatives(&learned, &d)
        );
    }
}
