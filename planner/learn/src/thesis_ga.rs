//! The GA as the dissertation's text describes it (Algorithms 1 and 2, eq. 6.1/6.2 read as
//! intended: bad demonstrations a chromosome *fits* are subtracted), `--method thesis-ga`. The
//! lab's code differs (see [`crate::seed_ga`], `--method seed-ga`): this variant keeps a fixed
//! population, merges mirrored AND/OR genes and never draws a gene that repeats a number.
//!
//! Choices where the seed is silent or self-contradictory (all in [`GaConfig`]):
//! - line 11 "select top 70 %" is done by roulette selection (the seed: "Selection, Algorithm 1
//!   line 11, was performed through the roulette selection method"), with replacement, weights
//!   `max(fitness, 0)` (uniform when all are 0);
//! - one-point crossover on `(left, constraint, right)` pairs consecutive offspring (DEAP's
//!   `varAnd`), cut after the first or second gene;
//! - Algorithm 2 draws `pos` from 0..=3 (its `if` branches test 0, 2 and 1|3, so its "1 to 4"
//!   is a typo): left 25 %, right 25 %, constraint 50 % with THEN/AND/OR weights 66/33/33;
//! - the result is the stored chromosome with the highest fitness, the first stored on ties; if
//!   nothing ever passed the threshold, the best individual ever evaluated.

use teamtree_tree::Goal;

use crate::chromosome::{cross_pairs, Chromosome, Dictionary, GaConfig, CONSTRAINTS};
use crate::demos::Demos;
use crate::language::Expr;
use crate::Rng;
use crate::{LearnError, Progress};

/// What the GA ends with.
#[derive(Debug, Clone)]
pub struct GaOutcome {
    pub tree: Expr,
    pub fitness: f64,
    /// Size of the dictionary at the end (objects included).
    pub dictionary: usize,
}

fn pair(rng: &mut Rng, n: usize) -> (u32, u32) {
    let l = rng.below(n);
    let mut r = rng.below(n - 1);
    if r >= l {
        r += 1;
    }
    (l as u32, r as u32)
}

fn new_individual(rng: &mut Rng, n: usize, config: &GaConfig) -> Chromosome {
    let (left, right) = pair(rng, n);
    Chromosome {
        left,
        constraint: CONSTRAINTS[rng.weighted(&config.new_weights)],
        right,
    }
}

/// Algorithm 2.
fn mutate(c: Chromosome, rng: &mut Rng, dict_len: usize, config: &GaConfig) -> Chromosome {
    let mut m = c;
    let pos = rng.below(4);
    let fresh = |rng: &mut Rng| -> Option<u32> {
        let distinct = if c.left == c.right { 1 } else { 2 };
        if dict_len <= distinct {
            return None;
        }
        loop {
            let v = rng.below(dict_len) as u32;
            if v != c.left && v != c.right {
                return Some(v);
            }
        }
    };
    match pos {
        0 => {
            if let Some(v) = fresh(rng) {
                m.left = v;
            }
        }
        2 => {
            if let Some(v) = fresh(rng) {
                m.right = v;
            }
        }
        _ => m.constraint = CONSTRAINTS[rng.weighted(&config.mutation_weights)],
    }
    m
}

/// Run Algorithms 1 and 2 on `demos`.
pub fn run(
    demos: &Demos,
    config: &GaConfig,
    seed: u64,
    progress: &mut dyn FnMut(Progress),
) -> Result<GaOutcome, LearnError> {
    config.check()?;
    let n = demos.objects();
    if n == 1 {
        return Ok(GaOutcome {
            tree: Expr::Leaf(0),
            fitness: 0.0,
            dictionary: 1,
        });
    }
    let mut rng = Rng::new(seed);
    let mut dict = Dictionary::new(demos, config);
    let threshold = config.threshold.unwrap_or(demos.good.len() as f64);
    let k = config.population;
    let mut best_seen: Option<(Chromosome, f64)> = None;

    let mut evaluate = |pop: &[Chromosome], dict: &mut Dictionary| -> Vec<f64> {
        pop.iter()
            .map(|&c| {
                let s = dict.score(c);
                if s.valid && best_seen.is_none_or(|(_, f)| s.fitness > f) {
                    best_seen = Some((c, s.fitness));
                }
                if s.valid && s.fitness > threshold {
                    dict.insert(c);
                }
                // The "bad dictionary" of Algorithm 1 is never read again; nothing to keep.
                s.fitness
            })
            .collect()
    };

    // Lines 1-9.
    let mut pop: Vec<Chromosome> = (0..k)
        .map(|_| new_individual(&mut rng, n, config))
        .collect();
    let mut fit = evaluate(&pop, &mut dict);

    let n_keep = ((k as f64) * config.keep_fraction).round() as usize;
    let n_dict = (((k as f64) * config.dict_fraction).round() as usize).min(k - n_keep.min(k));
    let n_keep = n_keep.min(k);
    for generation in 0..config.generations {
        // Line 11: roulette selection.
        let weights: Vec<f64> = fit.iter().map(|f| f.max(0.0)).collect();
        let mut offspring: Vec<Chromosome> =
            (0..n_keep).map(|_| pop[rng.weighted(&weights)]).collect();
        // Lines 13-14.
        let dict_len = dict.len();
        for _ in 0..n_dict {
            offspring.push(new_individual(&mut rng, dict_len, config));
        }
        while offspring.len() < k {
            offspring.push(new_individual(&mut rng, n, config));
        }
        // Line 15.
        cross_pairs(&mut offspring, config.crossover_prob, &mut rng);
        // Line 16.
        for c in offspring.iter_mut() {
            if rng.f64() < config.mutation_prob {
                *c = mutate(*c, &mut rng, dict.len(), config);
            }
        }
        // Lines 17-25.
        pop = offspring;
        fit = evaluate(&pop, &mut dict);
        let best = dict.best().map(|b| b.1).unwrap_or(f64::NEG_INFINITY);
        progress(Progress {
            step: generation + 1,
            total: config.generations,
            best_fitness: best,
        });
    }

    // Lines 27-28.
    let (tree, fitness) = match (dict.best(), best_seen) {
        (Some((id, f)), _) => (dict.decode(id), f),
        (None, Some((c, f))) => (dict.decode_chromosome(c), f),
        (None, None) => (
            Expr::chain(Goal::And, (0..n as u8).map(Expr::Leaf).collect()),
            0.0,
        ),
    };
    Ok(GaOutcome {
        tree,
        fitness,
        dictionary: dict.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operators_keep_numbers_in_range_and_distinct() {
        let mut rng = Rng::new(11);
        let cfg = GaConfig::default();
        for _ in 0..2000 {
            let c = new_individual(&mut rng, 6, &cfg);
            assert!(c.left < 6 && c.right < 6 && c.left != c.right);
            let m = mutate(c, &mut rng, 9, &cfg);
            assert!(m.left < 9 && m.right < 9);
            let changed = [
                m.left != c.left,
                m.right != c.right,
                m.constraint != c.constraint,
            ];
            assert!(
                changed.iter().filter(|x| **x).count() <= 1,
                "one gene at most"
            );
            if m.left != c.left {
                assert!(
                    m.left != c.right,
                    "Algorithm 2 draws a number other than both"
                );
            }
        }
        let (mut a, mut b) = (
            Chromosome {
                left: 0,
                constraint: Goal::Then,
                right: 1,
            },
            Chromosome {
                left: 2,
                constraint: Goal::Or,
                right: 3,
            },
        );
        Chromosome::crossover(&mut a, &mut b, &mut rng);
        assert_eq!((a.left, b.left, a.right, b.right), (0, 2, 3, 1));
    }

    #[test]
    fn constraint_mutation_prefers_then() {
        let mut rng = Rng::new(5);
        let cfg = GaConfig::default();
        let c = Chromosome {
            left: 0,
            constraint: Goal::Or,
            right: 1,
        };
        let mut then = 0;
        let mut total = 0;
        for _ in 0..4000 {
            let m = mutate(c, &mut rng, 2, &cfg);
            if m.left == c.left && m.right == c.right {
                total += 1;
                then += usize::from(m.constraint == Goal::Then);
            }
        }
        // 50 % of mutations touch the constraint; of those THEN is drawn 50 % of the time.
        let share = then as f64 / total as f64;
        assert!((0.2..0.35).contains(&share), "{share}");
    }
}
