//! The seed's compression-based encoding (6.1.2.1) and fitness (eq. 6.1/6.2).
//!
//! A chromosome is `(left, constraint, right)` where `left` and `right` are numbers in a growing
//! dictionary: `0..n` are the objects (the seed's `1..n`), and every chromosome whose fitness
//! passes the threshold is stored under the next number, so later chromosomes can build on it.
//!
//! Fitness (eq. 6.1/6.2): `score = (count_good - count_bad) * multiplier`, with
//! `multiplier = (multiplier_left + multiplier_right) * w_constraint` (objects count
//! [`GaConfig::leaf_multiplier`]; THEN 4, AND 1, OR 1). The seed's sentence on `count_bad`
//! ("the bad ones which do not [fit]") contradicts its stated intent; here `count_bad` counts the
//! bad demonstrations the chromosome *fits*, so fitting good ones is rewarded and fitting bad ones
//! penalised. A chromosome that uses an object twice fails: fitness 0, never stored.
//!
//! What "fits" means for a chromosome that covers only some objects:
//! - a good demonstration fits when its restriction to the chromosome's objects is a complete
//!   sequence of the chromosome (THEN: all of left before all of right; AND: both, any order;
//!   OR: exactly one);
//! - a bad demonstration fits when the chromosome covers every object in it and the
//!   demonstration is a prefix of one of its complete sequences (bad demonstrations may be
//!   partial). A chromosome that does not cover a bad demonstration says nothing about it;
//!   penalising every sub-tree that happens to order a bad demonstration's objects the same way
//!   would also penalise the true sub-trees (both legs appear in every bad demonstration of
//!   Fig. 6.2, so `(blue_leg AND green_leg)` would score below the threshold).

use std::collections::HashMap;

use teamtree_tree::Goal;

use crate::demos::Demos;
use crate::language::{positions, seq_mask, Eval, Expr, MAX_OBJECTS};
use crate::Rng;

/// Every parameter of the seed's GA; defaults from the seed where it gives them.
#[derive(Debug, Clone, PartialEq)]
pub struct GaConfig {
    /// k, individuals per generation (the seed does not say; the lab's code: 1 000). The lab's
    /// GA (`seed-ga`) draws this many at first and grows from there.
    pub population: usize,
    /// MAX_ITERS (the seed does not say; the lab's code: 20).
    pub generations: usize,
    /// Share of the next generation selected (by roulette) from the previous one: 0.7.
    pub keep_fraction: f64,
    /// Share of new individuals drawn from the whole dictionary: 0.15 (the rest, 0.15, are new
    /// individuals over the objects alone).
    pub dict_fraction: f64,
    /// p_c, probability that a pair of offspring is crossed over (one point): the lab's 0.8.
    pub crossover_prob: f64,
    /// p_m, probability that an offspring is mutated (Algorithm 2): the lab's 0.4.
    pub mutation_prob: f64,
    /// w_constraint of eq. 6.2 for THEN, AND, OR: 4, 1, 1.
    pub weights: [f64; 3],
    /// The multiplier of a single object (a leaf): 1.
    pub leaf_multiplier: f64,
    /// THRESH of Algorithm 1; `None` means the number of good demonstrations (the seed's example).
    pub threshold: Option<f64>,
    /// Constraint drawn by the mutation, THEN, AND, OR: the seed's (66 %, 33 %, 33 %), normalised.
    pub mutation_weights: [f64; 3],
    /// Constraint drawn for a new individual (the seed does not say; uniform).
    pub new_weights: [f64; 3],
    /// Not in the seed: score 0 for a chromosome that misses any good demonstration. Eq. 6.1
    /// as written lets a deep THEN chain that fits one good demonstration outscore a tree that
    /// fits all of them (the multiplier grows fourfold per THEN level); `false` keeps eq. 6.1.
    pub all_good_required: bool,
    /// seed-ga only: draw as the lab's program does, from numpy's and Python's Mersenne
    /// Twisters seeded with the run's seed ([`crate::seed_ga::run_lab_random`]; seeds below
    /// 2^32), instead of the crate's generator. A run is then the lab's own run of that seed.
    pub lab_random: bool,
}

impl Default for GaConfig {
    fn default() -> GaConfig {
        GaConfig {
            population: 1000,
            generations: 20,
            keep_fraction: 0.7,
            dict_fraction: 0.15,
            crossover_prob: 0.8,
            mutation_prob: 0.4,
            weights: [4.0, 1.0, 1.0],
            leaf_multiplier: 1.0,
            threshold: None,
            mutation_weights: [0.66, 0.33, 0.33],
            new_weights: [1.0, 1.0, 1.0],
            all_good_required: false,
            lab_random: false,
        }
    }
}

pub const CONSTRAINTS: [Goal; 3] = [Goal::Then, Goal::And, Goal::Or];

fn constraint_index(g: Goal) -> usize {
    match g {
        Goal::Then => 0,
        Goal::And => 1,
        _ => 2,
    }
}

impl GaConfig {
    /// Eq. 6.1 (with [`GaConfig::all_good_required`]).
    pub fn score(&self, count_good: f64, goods: usize, count_bad: f64, multiplier: f64) -> f64 {
        if self.all_good_required && count_good < goods as f64 {
            return 0.0;
        }
        (count_good - count_bad) * multiplier
    }

    pub fn weight(&self, g: Goal) -> f64 {
        self.weights[constraint_index(g)]
    }

    /// Reject settings the GA cannot run with.
    pub fn check(&self) -> Result<(), crate::LearnError> {
        let bad = |name: &'static str, value: String, why: &'static str| {
            Err(crate::LearnError::Config { name, value, why })
        };
        if self.population < 2 {
            return bad(
                "population",
                self.population.to_string(),
                "needs at least 2 individuals",
            );
        }
        for (name, v) in [
            ("keep_fraction", self.keep_fraction),
            ("dict_fraction", self.dict_fraction),
            ("crossover_prob", self.crossover_prob),
            ("mutation_prob", self.mutation_prob),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(name, v.to_string(), "must lie in [0, 1]");
            }
        }
        if self.keep_fraction + self.dict_fraction > 1.0 {
            return bad(
                "dict_fraction",
                self.dict_fraction.to_string(),
                "keep_fraction + dict_fraction must be at most 1",
            );
        }
        for (name, w) in [
            ("mutation_weights", self.mutation_weights),
            ("new_weights", self.new_weights),
        ] {
            if w.iter().any(|x| x.is_nan() || *x < 0.0 || !x.is_finite())
                || w.iter().sum::<f64>() <= 0.0
            {
                return bad(
                    name,
                    format!("{w:?}"),
                    "weights must be finite, non-negative, not all zero",
                );
            }
        }
        if self
            .weights
            .iter()
            .chain([&self.leaf_multiplier])
            .any(|x| !x.is_finite())
        {
            return bad("weights", format!("{:?}", self.weights), "must be finite");
        }
        Ok(())
    }
}

/// `(number_left, constraint, number_right)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Chromosome {
    pub left: u32,
    pub constraint: Goal,
    pub right: u32,
}

impl Chromosome {
    /// One-point crossover of two 3-gene chromosomes (DEAP's `cxOnePoint`, its point from
    /// Python's `randrange`): cut after the first gene (constraint and right swap) or the
    /// second (right swaps), each half the time.
    pub fn crossover(a: &mut Chromosome, b: &mut Chromosome, rng: &mut impl Draws) {
        if rng.python_below(2) == 0 {
            std::mem::swap(&mut a.constraint, &mut b.constraint);
        }
        std::mem::swap(&mut a.right, &mut b.right);
    }
}

/// DEAP's `varAnd` crossover step, as the lab's loop runs it: consecutive pairs `(0, 1), (2,
/// 3), ...` are crossed, each when numpy's coin falls below `p`.
pub fn cross_pairs(pop: &mut [Chromosome], p: f64, rng: &mut impl Draws) {
    for i in (1..pop.len()).step_by(2) {
        if rng.numpy_unit() < p {
            let (a, b) = pop.split_at_mut(i);
            Chromosome::crossover(&mut a[i - 1], &mut b[0], rng);
        }
    }
}

/// The kinds of draw the lab's program makes: numpy's `randint` and `random` (genes,
/// mutations, the crossover and mutation coin flips) and Python's `randrange` and `random`
/// (DEAP's crossover point and roulette). The crate's [`Rng`] serves all four from one
/// stream; [`crate::mt19937::LabRandom`] as the lab's program draws them.
pub trait Draws {
    fn numpy_below(&mut self, n: usize) -> usize;
    fn numpy_unit(&mut self) -> f64;
    fn python_below(&mut self, n: usize) -> usize;
    fn python_unit(&mut self) -> f64;
}

impl Draws for Rng {
    fn numpy_below(&mut self, n: usize) -> usize {
        self.below(n)
    }
    fn numpy_unit(&mut self) -> f64 {
        self.f64()
    }
    fn python_below(&mut self, n: usize) -> usize {
        self.below(n)
    }
    fn python_unit(&mut self) -> f64 {
        self.f64()
    }
}

/// One dictionary entry: an object or a stored chromosome, with what it makes of each
/// demonstration (so a new chromosome is scored from its two parts without decoding).
#[derive(Debug, Clone)]
struct Entry {
    gene: Option<Chromosome>,
    mask: u64,
    multiplier: f64,
    good: Vec<Eval>,
    bad: Vec<Eval>,
    fitness: f64,
}

/// The outcome of scoring a chromosome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scored {
    pub fitness: f64,
    /// False when it repeats an object (a fail).
    pub valid: bool,
}

/// The compression dictionary plus the demonstrations it is scored against.
#[derive(Debug, Clone)]
pub struct Dictionary {
    entries: Vec<Entry>,
    index: HashMap<(u32, usize, u32), u32>,
    objects: usize,
    bad_masks: Vec<u64>,
    config: GaConfig,
}

impl Dictionary {
    /// A dictionary holding only the objects of `demos`.
    pub fn new(demos: &Demos, config: &GaConfig) -> Dictionary {
        let good_pos: Vec<[u32; MAX_OBJECTS]> =
            demos.good.iter().filter_map(|d| positions(d)).collect();
        let bad_pos: Vec<[u32; MAX_OBJECTS]> =
            demos.bad.iter().filter_map(|d| positions(d)).collect();
        let entries = (0..demos.objects())
            .map(|o| Entry {
                gene: None,
                mask: 1 << o,
                multiplier: config.leaf_multiplier,
                good: good_pos.iter().map(|p| Eval::leaf(p[o])).collect(),
                bad: bad_pos.iter().map(|p| Eval::leaf(p[o])).collect(),
                fitness: 0.0,
            })
            .collect();
        Dictionary {
            entries,
            index: HashMap::new(),
            objects: demos.objects(),
            bad_masks: demos.bad.iter().map(|d| seq_mask(d)).collect(),
            config: config.clone(),
        }
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Number of base objects.
    pub fn objects(&self) -> usize {
        self.objects
    }

    fn combine(&self, c: Chromosome) -> Option<Entry> {
        let (l, r) = (
            self.entries.get(c.left as usize)?,
            self.entries.get(c.right as usize)?,
        );
        if c.left == c.right || l.mask & r.mask != 0 {
            return None;
        }
        let mask = l.mask | r.mask;
        let multiplier = (l.multiplier + r.multiplier) * self.config.weight(c.constraint);
        let good: Vec<Eval> = l
            .good
            .iter()
            .zip(&r.good)
            .map(|(a, b)| Eval::combine(c.constraint, *a, *b))
            .collect();
        let bad: Vec<Eval> = l
            .bad
            .iter()
            .zip(&r.bad)
            .map(|(a, b)| Eval::combine(c.constraint, *a, *b))
            .collect();
        let count_good = good.iter().filter(|e| e.complete).count() as f64;
        let count_bad = bad
            .iter()
            .zip(&self.bad_masks)
            .filter(|(e, m)| **m & !mask == 0 && e.prefix)
            .count() as f64;
        let fitness = self
            .config
            .score(count_good, good.len(), count_bad, multiplier);
        Some(Entry {
            gene: Some(c),
            mask,
            multiplier,
            good,
            bad,
            fitness,
        })
    }

    /// Eq. 6.1/6.2 for `c`.
    pub fn score(&self, c: Chromosome) -> Scored {
        match self.combine(c) {
            Some(e) => Scored {
                fitness: e.fitness,
                valid: true,
            },
            None => Scored {
                fitness: 0.0,
                valid: false,
            },
        }
    }

    /// Store `c` under a new number unless it (or its mirror, for AND and OR) is already
    /// stored or it fails; returns its number.
    pub fn insert(&mut self, c: Chromosome) -> Option<u32> {
        let key = (c.left, constraint_index(c.constraint), c.right);
        let mirror = (c.right, key.1, c.left);
        if let Some(&id) = self.index.get(&key) {
            return Some(id);
        }
        if c.constraint != Goal::Then {
            if let Some(&id) = self.index.get(&mirror) {
                return Some(id);
            }
        }
        let entry = self.combine(c)?;
        let id = self.entries.len() as u32;
        self.entries.push(entry);
        self.index.insert(key, id);
        Some(id)
    }

    /// The stored chromosome with the highest fitness (the first stored, on ties).
    pub fn best(&self) -> Option<(u32, f64)> {
        let mut best: Option<(u32, f64)> = None;
        for (i, e) in self.entries.iter().enumerate().skip(self.objects) {
            if best.is_none_or(|(_, f)| e.fitness > f) {
                best = Some((i as u32, e.fitness));
            }
        }
        best
    }

    /// Decode a number into the tree it stands for (objects as leaves).
    pub fn decode(&self, id: u32) -> Expr {
        match self.entries.get(id as usize).and_then(|e| e.gene) {
            None => Expr::Leaf(id as u8),
            Some(c) => Expr::op(c.constraint, self.decode(c.left), self.decode(c.right)),
        }
    }

    /// Decode a chromosome that may not be stored.
    pub fn decode_chromosome(&self, c: Chromosome) -> Expr {
        Expr::op(c.constraint, self.decode(c.left), self.decode(c.right))
    }
}

/// Eq. 6.1/6.2 for a whole tree (binary form; n-ary nodes count as left-nested binary ones),
/// with "fits" as for chromosomes.
pub fn tree_fitness(tree: &Expr, demos: &Demos, config: &GaConfig) -> f64 {
    fn mult(e: &Expr, config: &GaConfig) -> f64 {
        match e {
            Expr::Leaf(_) => config.leaf_multiplier,
            Expr::Op(g, cs) => {
                let mut it = cs.iter();
                let first = it.next().map(|c| mult(c, config)).unwrap_or(0.0);
                it.fold(first, |acc, c| (acc + mult(c, config)) * config.weight(*g))
            }
        }
    }
    let mask = tree.mask();
    let good = demos
        .good
        .iter()
        .filter_map(|d| positions(d))
        .filter(|p| tree.eval(p).complete)
        .count() as f64;
    let bad = demos
        .bad
        .iter()
        .filter(|d| seq_mask(d) & !mask == 0)
        .filter_map(|d| positions(d))
        .filter(|p| tree.eval(p).prefix)
        .count() as f64;
    config.score(good, demos.good.len(), bad, mult(tree, config))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig62() -> Demos {
        let good = vec![
            vec![
                "blue_leg",
                "green_leg",
                "yellow_bar",
                "pink_bar",
                "orange_top",
            ],
            vec![
                "blue_leg",
                "green_leg",
                "pink_bar",
                "yellow_bar",
                "purple_top",
            ],
            vec![
                "green_leg",
                "blue_leg",
                "pink_bar",
                "yellow_bar",
                "orange_top",
            ],
        ];
        let bad = vec![
            vec![
                "pink_bar",
                "purple_top",
                "yellow_bar",
                "blue_leg",
                "green_leg",
            ],
            vec![
                "yellow_bar",
                "pink_bar",
                "orange_top",
                "blue_leg",
                "green_leg",
            ],
        ];
        match Demos::from_names(&good, &bad, "fig6.2") {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn fitness_rewards_good_and_penalises_bad() {
        let d = fig62();
        let cfg = GaConfig::default();
        let dict = Dictionary::new(&d, &cfg);
        // Objects: 0 blue_leg, 1 green_leg, 2 yellow_bar, 3 pink_bar, 4 orange_top, 5 purple_top.
        let c = |l, g, r| Chromosome {
            left: l,
            constraint: g,
            right: r,
        };
        // Fits all three good demonstrations: 3 * (1 + 1) * 1.
        assert_eq!(dict.score(c(0, Goal::And, 1)).fitness, 6.0);
        // blue before green fits two of three.
        assert_eq!(dict.score(c(0, Goal::Then, 1)).fitness, 2.0 * 8.0);
        // Exactly one top in every good demonstration.
        assert_eq!(dict.score(c(4, Goal::Or, 5)).fitness, 6.0);
        assert_eq!(dict.score(c(4, Goal::And, 5)).fitness, 0.0);
        // Repeats an object: a fail.
        assert!(!dict.score(c(2, Goal::Then, 2)).valid);

        let t = |s: &str| {
            let node = match teamtree_tree::parse(s) {
                Ok(n) => n,
                Err(e) => panic!("{e}"),
            };
            let mut a = d.alphabet.clone();
            match Expr::from_node(&node, &mut a) {
                Ok(e) => e,
                Err(e) => panic!("{e}"),
            }
        };
        let truth = t("((((PLACE green_leg)AND(PLACE blue_leg))THEN((PLACE yellow_bar)AND(PLACE pink_bar)))THEN((PLACE orange_top)OR(PLACE purple_top)))");
        // ((2 + 2) * 4 + 2) * 4 = 72 per good demonstration, no bad fitted.
        assert_eq!(tree_fitness(&truth, &d, &cfg), 3.0 * 72.0);
        // Any order at all: fits every good and both bad demonstrations.
        let loose = t("((((PLACE green_leg)AND(PLACE blue_leg))AND((PLACE yellow_bar)AND(PLACE pink_bar)))AND((PLACE orange_top)OR(PLACE purple_top)))");
        let loose_mult = (2.0 + 2.0) + 2.0;
        assert_eq!(tree_fitness(&loose, &d, &cfg), (3.0 - 2.0) * loose_mult);
        // Fitting a bad demonstration costs as much as fitting a good one earns.
        let only_good = Demos {
            bad: vec![],
            ..d.clone()
        };
        assert_eq!(tree_fitness(&loose, &only_good, &cfg), 3.0 * loose_mult);
        assert!(tree_fitness(&truth, &d, &cfg) > tree_fitness(&loose, &d, &cfg));
    }

    #[test]
    fn dictionary_stores_decodes_and_dedupes() {
        let d = fig62();
        let mut dict = Dictionary::new(&d, &GaConfig::default());
        let legs = dict.insert(Chromosome {
            left: 0,
            constraint: Goal::And,
            right: 1,
        });
        assert_eq!(legs, Some(6));
        assert_eq!(
            dict.insert(Chromosome {
                left: 1,
                constraint: Goal::And,
                right: 0
            }),
            Some(6),
            "mirror of an AND"
        );
        let bars = dict.insert(Chromosome {
            left: 2,
            constraint: Goal::And,
            right: 3,
        });
        let base = dict.insert(Chromosome {
            left: 6,
            constraint: Goal::Then,
            right: 7,
        });
        assert_eq!((bars, base), (Some(7), Some(8)));
        assert_eq!(
            dict.insert(Chromosome {
                left: 6,
                constraint: Goal::Then,
                right: 0
            }),
            None,
            "repeats blue_leg"
        );
        let tree = dict.decode(8).to_node(&d.alphabet).to_string();
        assert_eq!(
            tree,
            "(((PLACE blue_leg)AND(PLACE green_leg))THEN((PLACE yellow_bar)AND(PLACE pink_bar)))"
        );
        assert_eq!(dict.best().map(|b| b.0), Some(8));
    }
}
