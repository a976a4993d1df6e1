//! How correctness and time scale with the number of objects and demonstrations: random truth
//! trees, good demonstrations drawn uniformly from their language, bad ones made by breaking
//! drawn sequences (swapping two objects, adding one from another OR branch, cutting short),
//! each checked to be no prefix of any sequence of the truth.
//!
//! `cargo run --release -p teamtree-learn --example bench_learn` prints the table.

use std::time::{Duration, Instant};

use teamtree_tree::Goal;

use crate::language::{Alphabet, Expr};
use crate::{language, learn, Demos, GaConfig, LearnError, Method, Rng};

/// A random binary THEN/AND/OR tree over objects `0..n` (THEN 40 %, AND 40 %, OR 20 %).
pub fn random_tree(n: usize, rng: &mut Rng) -> Expr {
    let mut objs: Vec<u8> = (0..n as u8).collect();
    for i in (1..objs.len()).rev() {
        objs.swap(i, rng.below(i + 1));
    }
    fn split(objs: &[u8], rng: &mut Rng) -> Expr {
        if objs.len() == 1 {
            return Expr::Leaf(objs[0]);
        }
        let cut = 1 + rng.below(objs.len() - 1);
        let g = [Goal::Then, Goal::And, Goal::Or][rng.weighted(&[0.4, 0.4, 0.2])];
        Expr::op(g, split(&objs[..cut], rng), split(&objs[cut..], rng))
    }
    split(&objs, rng)
}

/// Object names for a random tree.
pub fn names(n: usize) -> Vec<String> {
    (0..n).map(|i| format!("o{i}")).collect()
}

/// `good` sequences drawn from `truth` and `bad` broken ones, as object names.
pub fn random_demos(
    truth: &Expr,
    n: usize,
    good: usize,
    bad: usize,
    rng: &mut Rng,
) -> (Vec<Vec<String>>, Vec<Vec<String>>) {
    let names = names(n);
    let to_names = |w: &[u8]| {
        w.iter()
            .map(|&o| names[o as usize].clone())
            .collect::<Vec<String>>()
    };
    let good_words = truth.sample(good, rng);
    let mut bad_words = Vec::new();
    let mut seen = 0u64;
    for w in &good_words {
        seen |= language::seq_mask(w);
    }
    let mut tries = 0;
    while bad_words.len() < bad && tries < 100 * bad.max(1) {
        tries += 1;
        let mut w = truth.sample(1, rng).pop().unwrap_or_default();
        match rng.below(3) {
            0 if w.len() >= 2 => {
                let (i, j) = (rng.below(w.len()), rng.below(w.len()));
                w.swap(i, j);
            }
            1 => {
                // An object the sequence lacks (another OR branch), seen in some good demo.
                let missing: Vec<u8> = (0..n as u8)
                    .filter(|o| seen & (1 << o) != 0 && !w.contains(o))
                    .collect();
                if missing.is_empty() {
                    continue;
                }
                let o = missing[rng.below(missing.len())];
                let at = rng.below(w.len() + 1);
                w.insert(at, o);
            }
            _ => {
                if w.len() >= 2 {
                    let (i, j) = (rng.below(w.len()), rng.below(w.len()));
                    w.swap(i, j);
                }
                let keep = 1 + rng.below(w.len());
                w.truncate(keep);
            }
        }
        // Bad demonstrations only name objects the good ones use.
        if language::seq_mask(&w) & !seen != 0 || truth.accepts_prefix(&w) {
            continue;
        }
        bad_words.push(w);
    }
    (
        good_words.iter().map(|w| to_names(w)).collect(),
        bad_words.iter().map(|w| to_names(w)).collect(),
    )
}

/// A good demonstration with a mistake a person makes: two neighbours swapped (or, when no
/// swap breaks it, one object left out), so the truth no longer accepts it. A single object is
/// left as it is (an empty demonstration is not one).
pub fn with_mistake(word: &[u8], truth: &Expr, rng: &mut Rng) -> Vec<u8> {
    let mut w = word.to_vec();
    for _ in 0..20 {
        if w.len() < 2 {
            break;
        }
        let i = rng.below(w.len() - 1);
        w.swap(i, i + 1);
        if !truth.accepts(&w) {
            return w;
        }
        w.swap(i, i + 1);
    }
    // Leaving an object out always breaks a complete sequence (OR branches share no object).
    if w.len() > 1 {
        let i = rng.below(w.len());
        w.remove(i);
    }
    w
}

/// What a trial is made of: random truths over `objects` objects, `good` demonstrations drawn
/// from their language (`noisy` of them then given a mistake, [`with_mistake`]) and `bad`
/// broken ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Case {
    pub objects: usize,
    pub good: usize,
    pub bad: usize,
    pub noisy: usize,
}

/// One line of the scaling table.
#[derive(Debug, Clone)]
pub struct BenchRow {
    pub method: Method,
    pub case: Case,
    pub trials: usize,
    /// Learned trees with the truth's language.
    pub correct: usize,
    /// Learned trees that accept every good and no bad demonstration.
    pub consistent: usize,
    /// Runs that learned nothing (an error such as [`LearnError::NothingLearned`]).
    pub failed: usize,
    pub mean: Duration,
    pub max: Duration,
}

/// `trials` random truths and demonstrations as `case` says, learned by `method`.
pub fn bench(
    method: Method,
    config: &GaConfig,
    case: Case,
    trials: usize,
    seed: u64,
) -> Result<BenchRow, LearnError> {
    bench_learning(method, config, case, trials, seed, false)
}

/// [`bench`] for `infer` with the confirm step's question about a suspect demonstration
/// ([`crate::ambiguity::suspect`]) answered as the truth says: a suspect the truth rejects
/// ("yes, that was a mistake") is left out before learning.
pub fn bench_asking(
    config: &GaConfig,
    case: Case,
    trials: usize,
    seed: u64,
) -> Result<BenchRow, LearnError> {
    bench_learning(Method::Infer, config, case, trials, seed, true)
}

fn bench_learning(
    method: Method,
    config: &GaConfig,
    case: Case,
    trials: usize,
    seed: u64,
    ask_suspects: bool,
) -> Result<BenchRow, LearnError> {
    let mut rng = Rng::new(seed);
    let mut row = BenchRow {
        method,
        case,
        trials,
        correct: 0,
        consistent: 0,
        failed: 0,
        mean: Duration::ZERO,
        max: Duration::ZERO,
    };
    let mut total = Duration::ZERO;
    let mut alphabet = Alphabet::new();
    for name in names(case.objects) {
        alphabet.intern(&name)?;
    }
    for t in 0..trials {
        let truth = random_tree(case.objects, &mut rng);
        let (mut g, b) = random_demos(&truth, case.objects, case.good, case.bad, &mut rng);
        for word in g.iter_mut().take(case.noisy) {
            let ids = alphabet.ids(word).unwrap_or_default();
            let broken = with_mistake(&ids, &truth, &mut rng);
            *word = broken
                .iter()
                .map(|&o| alphabet.name(o).to_string())
                .collect();
        }
        let mut demos = Demos::from_names(&g, &b, "bench")?;
        let mut a = demos.alphabet.clone();
        let truth_here = Expr::from_node(&truth.to_node(&alphabet), &mut a)?;
        let start = Instant::now();
        // Each suspect asked about in turn, answered truthfully; a "no" ends the questions.
        while let Some(s) = crate::ambiguity::suspect(&demos).filter(|_| ask_suspects) {
            if truth_here.accepts(&demos.good[s.index]) {
                break;
            }
            demos.good.remove(s.index);
        }
        let learned = learn(
            &demos,
            method,
            config,
            seed.wrapping_add(t as u64),
            &mut |_| {},
        );
        let took = start.elapsed();
        total += took;
        row.max = row.max.max(took);
        let learned = match learned {
            Ok(l) => l,
            Err(LearnError::NothingLearned { .. }) => {
                row.failed += 1;
                continue;
            }
            Err(e) => return Err(e),
        };
        if language::same_language_expr(&learned.expr, &truth_here) {
            row.correct += 1;
        }
        if learned.good_accepted == demos.good.len() && learned.bad_accepted == 0 {
            row.consistent += 1;
        }
    }
    row.mean = total / trials.max(1) as u32;
    Ok(row)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_demonstrations_are_good_and_bad_for_the_truth() {
        let mut rng = Rng::new(3);
        for _ in 0..20 {
            let truth = random_tree(8, &mut rng);
            assert_eq!(truth.leaves(), 8);
            let (g, b) = random_demos(&truth, 8, 5, 5, &mut rng);
            let mut alphabet = Alphabet::new();
            for name in names(8) {
                let _ = alphabet.intern(&name);
            }
            for w in &g {
                let ids = alphabet.ids(w).unwrap_or_default();
                assert!(truth.accepts(&ids), "{w:?}");
            }
            for w in &b {
                let ids = alphabet.ids(w).unwrap_or_default();
                assert!(!ids.is_empty() && !truth.accepts_prefix(&ids), "{w:?}");
            }
            let word = truth.sample(1, &mut rng).pop().unwrap_or_default();
            let broken = with_mistake(&word, &truth, &mut rng);
            assert!(truth.accepts(&word), "{word:?}");
            assert!(
                word.len() == 1 || !truth.accepts(&broken),
                "{word:?} {broken:?}"
            );
        }
    }
}
