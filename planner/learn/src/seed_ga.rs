//! The seed's GA as the lab's public code runs it (anima-unr/
//! Distributed_Collaborative_Task_Tree_GA_learning_executing, `launching_file_from_web/src/`
//! `hierarchicalGA.py`, `task_ops.py`, `config.py`), rewritten, not copied: that repository
//! carries no licence. Every rule below is the Python's, quirks included, because the quirks are
//! what make it learn Fig. 6.2 (the lab measured 17 of 20 seeds with population 1 000 and
//! 20 generations; the seed reports 9 of 10):
//!
//! - **What a rule makes of a demonstration** ([`Look`]): the demonstration is turned into each
//!   object's position (`-1` when absent); a rule answers `ok` and a position span `lo..hi`.
//!   An object is ok when present. THEN is ok when both sides are ok and the left side ends
//!   before the right one begins; AND when both are ok; OR when exactly one is. A rule that uses
//!   an object twice (or the same rule on both sides) is never ok. The spans of failed sides
//!   still flow upwards exactly as in the Python, `-1`s included.
//! - **Fitness** ([`RuleBook::fitness`]): `max((good ok - bad rejected) * multiplier, 0)`, the
//!   multiplier `(left + right) * w` with `w` THEN 4, AND 1, OR 1 and 1 per object. Bad
//!   demonstrations the rule *rejects* are subtracted, so the score is highest when the rule
//!   fits every good demonstration and *also* fits the bad ones; a rule that fits every good
//!   one scores `goods - bads` times its multiplier. This reads like a bug, and it is what makes
//!   the GA work on Fig. 6.2: a rule that misses a good demonstration loses a whole multiplier.
//!   It is also where the GA cannot work: with as many bad demonstrations as good ones every
//!   rule that rejects them all scores 0 and is never stored; with more bad than good nothing
//!   is learned at all ([`LearnError::NothingLearned`]).
//! - **The dictionary**: every evaluated gene is remembered under its literal
//!   `(left, constraint, right)` (mirrored AND/OR genes are different genes); a gene is stored as
//!   a new rule, under the next number, when its score exceeds the number of good
//!   demonstrations times the generation of its deeper side (objects are generation 0, so any
//!   positive score stores a gene of two objects).
//! - **Population** ([`run`]): the first generation draws `population` genes with numbers below
//!   the last rule's number (so, at first, never the last object, and never the newest rule
//!   later: numpy's `randint` excludes its bound); constraints THEN 50 %, AND 25 %, OR 25 %;
//!   left and right may be equal. Each generation keeps `floor(len * keep)` genes chosen by
//!   DEAP's `selRoulette` (none at all when every fitness is 0), adds `ceil(population *
//!   (1 - keep / 2))` new genes over the dictionary and as many over the objects alone (so the
//!   population grows from 1 000 to about 4 300), crosses consecutive pairs at one point with
//!   `crossover_prob`, and mutates each gene with `mutation_prob` (left or right number, 25 %
//!   each, redrawn until it differs from both; else the constraint, drawn as above).
//! - **The result**: the stored rule with the highest fitness, the first stored on ties, among
//!   those with at least `objects / 2` operators (shorter ones count -1).
//!
//! Parameters come from [`GaConfig`]: `population`, `generations`, `keep_fraction` (the
//! Python's `bestholdover`), `crossover_prob`, `mutation_prob`, `weights`, `leaf_multiplier`.
//! The lab's values are [`GaConfig::default`]'s. Random numbers: [`run`] takes them from the
//! crate's [`Rng`] (a seed there is a seed here only for a harness that hands the lab's program
//! the same draws, scripts/lab-ga-oracle.py `runs`); [`run_lab_random`] from numpy's and
//! Python's Mersenne Twisters seeded as the lab's program seeds them ([`crate::mt19937`]), so
//! a seed means the unmodified program's own run.

use std::collections::HashMap;

use teamtree_tree::Goal;

use crate::chromosome::{cross_pairs, Chromosome, Draws, GaConfig};
use crate::demos::Demos;
use crate::language::Expr;
use crate::mt19937::LabRandom;
use crate::Rng;
use crate::{LearnError, Progress};

/// numpy's draws from numpy's generator, Python's from Python's.
impl Draws for LabRandom {
    fn numpy_below(&mut self, n: usize) -> usize {
        self.numpy.numpy_below(n)
    }
    fn numpy_unit(&mut self) -> f64 {
        self.numpy.unit()
    }
    fn python_below(&mut self, n: usize) -> usize {
        self.python.python_below(n)
    }
    fn python_unit(&mut self) -> f64 {
        self.python.unit()
    }
}

/// What a rule makes of one demonstration: the Python's `(ok, lo, hi)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Look {
    pub ok: bool,
    pub lo: i64,
    pub hi: i64,
}

impl Look {
    /// An object at `position` (`-1` when the demonstration lacks it).
    pub fn object(position: i64) -> Look {
        Look {
            ok: position >= 0,
            lo: position,
            hi: position,
        }
    }

    /// `getThen`, `getAnd`, `getOr` applied to the two sides' looks.
    pub fn combine(op: Goal, l: Look, r: Look, duplicates: bool) -> Look {
        // The Python's `min` that skips a -1 when the other side has a position.
        let lo_present = if l.lo != -1 && r.lo != -1 {
            l.lo.min(r.lo)
        } else {
            l.lo.max(r.lo)
        };
        let hi = l.hi.max(r.hi);
        match op {
            Goal::Then => Look {
                ok: l.ok && r.ok && l.hi < r.lo && !duplicates,
                lo: l.lo,
                hi: r.hi,
            },
            Goal::And => {
                let ok = l.ok && r.ok && !duplicates;
                Look {
                    ok,
                    lo: if ok { l.lo.min(r.lo) } else { lo_present },
                    hi,
                }
            }
            _ => {
                let ok = l.ok != r.ok && !duplicates;
                Look {
                    ok,
                    lo: if ok { lo_present } else { l.lo.min(r.lo) },
                    hi,
                }
            }
        }
    }
}

/// A stored rule: an object or a gene over two stored rules.
#[derive(Debug, Clone)]
struct Rule {
    gene: Option<Chromosome>,
    /// Objects are generation 0; a gene is one more than its deeper side.
    generation: u32,
    mask: u64,
    duplicates: bool,
    multiplier: f64,
    /// Operators in the rule's tree (the Python's `len(constraints_dict[rule])`).
    operators: u32,
    /// Looks on the good demonstrations, then on the bad ones.
    looks: Vec<Look>,
    score: f64,
}

/// The Python's `rule_dict`, `funct_dict` and `bad_funct_dict`: the stored rules and the score
/// of every gene ever evaluated.
#[derive(Debug, Clone)]
pub struct RuleBook {
    rules: Vec<Rule>,
    /// Score of every evaluated gene, and its rule number if it was stored.
    seen: HashMap<Chromosome, (f64, Option<u32>)>,
    objects: usize,
    goods: usize,
    weights: [f64; 3],
    evaluations: usize,
}

impl RuleBook {
    /// The objects of `demos` as rules `0..n`.
    pub fn new(demos: &Demos, config: &GaConfig) -> RuleBook {
        let n = demos.objects();
        let position = |d: &[u8], o: usize| -> i64 {
            d.iter()
                .position(|&x| x as usize == o)
                .map_or(-1, |p| p as i64)
        };
        let rules = (0..n)
            .map(|o| Rule {
                gene: None,
                generation: 0,
                mask: 1 << o,
                duplicates: false,
                multiplier: config.leaf_multiplier,
                operators: 0,
                looks: demos
                    .good
                    .iter()
                    .chain(&demos.bad)
                    .map(|d| Look::object(position(d, o)))
                    .collect(),
                score: -1.0,
            })
            .collect();
        RuleBook {
            rules,
            seen: HashMap::new(),
            objects: n,
            goods: demos.good.len(),
            weights: config.weights,
            evaluations: 0,
        }
    }

    /// Rules stored so far, objects included.
    pub fn len(&self) -> usize {
        self.rules.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rules.is_empty()
    }

    /// Genes scored (each once; later looks are answered from memory).
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The rule number `c` was stored under, if it was.
    pub fn rule_of(&self, c: Chromosome) -> Option<u32> {
        self.seen.get(&c).and_then(|s| s.1)
    }

    fn weight(&self, op: Goal) -> f64 {
        match op {
            Goal::Then => self.weights[0],
            Goal::And => self.weights[1],
            _ => self.weights[2],
        }
    }

    fn build(&self, c: Chromosome) -> Result<Rule, LearnError> {
        let side = |n: u32| {
            self.rules.get(n as usize).ok_or(LearnError::UnknownRule {
                left: c.left,
                constraint: c.constraint.to_string(),
                right: c.right,
                missing: n,
                rules: self.rules.len(),
            })
        };
        let (l, r) = (side(c.left)?, side(c.right)?);
        let duplicates = l.duplicates || r.duplicates || l.mask & r.mask != 0;
        let looks = l
            .looks
            .iter()
            .zip(&r.looks)
            .map(|(a, b)| Look::combine(c.constraint, *a, *b, duplicates))
            .collect::<Vec<Look>>();
        let good_ok = looks[..self.goods].iter().filter(|x| x.ok).count() as f64;
        let bad_rejected = looks[self.goods..].iter().filter(|x| !x.ok).count() as f64;
        let multiplier = (l.multiplier + r.multiplier) * self.weight(c.constraint);
        Ok(Rule {
            gene: Some(c),
            generation: l.generation.max(r.generation) + 1,
            mask: l.mask | r.mask,
            duplicates,
            multiplier,
            operators: 1 + l.operators + r.operators,
            looks,
            score: ((good_ok - bad_rejected) * multiplier).max(0.0),
        })
    }

    /// `taskFitness`: the gene's score, stored as a new rule when it passes the threshold.
    pub fn fitness(&mut self, c: Chromosome) -> Result<f64, LearnError> {
        if let Some(&(score, _)) = self.seen.get(&c) {
            return Ok(score);
        }
        let rule = self.build(c)?;
        self.evaluations += 1;
        let score = rule.score;
        let deeper = rule.generation - 1;
        let stored = if score > f64::from(deeper) * self.goods as f64 {
            self.rules.push(rule);
            Some(self.rules.len() as u32 - 1)
        } else {
            None
        };
        self.seen.insert(c, (score, stored));
        Ok(score)
    }

    /// The final decode: the stored rule with the highest fitness (first on ties) among those
    /// with at least `objects / 2` operators (shorter ones count -1).
    pub fn best(&self) -> Option<(u32, f64)> {
        let mut best: Option<(u32, f64)> = None;
        for (i, rule) in self.rules.iter().enumerate().skip(self.objects) {
            let fit = if (rule.operators as usize) < self.objects / 2 {
                -1.0
            } else {
                rule.score
            };
            if best.is_none_or(|(_, f)| fit > f) {
                best = Some((i as u32, fit));
            }
        }
        best
    }

    /// The tree rule `id` stands for.
    pub fn decode(&self, id: u32) -> Expr {
        match self.rules.get(id as usize).and_then(|r| r.gene) {
            None => Expr::Leaf(id as u8),
            Some(c) => Expr::op(c.constraint, self.decode(c.left), self.decode(c.right)),
        }
    }

    /// The Python's `get_last_rule_number()`: the newest rule's number.
    fn last_rule_number(&self) -> usize {
        self.rules.len() - 1
    }
}

/// What the GA ends with.
#[derive(Debug, Clone)]
pub struct SeedGaOutcome {
    pub tree: Expr,
    pub fitness: f64,
    /// Rules stored at the end (objects included).
    pub rules: usize,
    /// Genes scored over the run.
    pub evaluations: usize,
    /// Individuals in the last generation.
    pub population: usize,
}

/// `genConstraint`: `randint(4)`, 0 and 1 THEN, 2 AND, 3 OR.
fn constraint(rng: &mut impl Draws) -> Goal {
    match rng.numpy_below(4) {
        0 | 1 => Goal::Then,
        2 => Goal::And,
        _ => Goal::Or,
    }
}

/// `individual` (numbers below `bound`, left and right drawn independently).
fn gene(rng: &mut impl Draws, bound: usize) -> Chromosome {
    let left = rng.numpy_below(bound) as u32;
    let constraint = constraint(rng);
    let right = rng.numpy_below(bound) as u32;
    Chromosome {
        left,
        constraint,
        right,
    }
}

/// `mutString`. A number is redrawn until it differs from both; with no such number below
/// `bound` (two or three objects) the gene is left as it is, where the Python would loop.
fn mutate<D: Draws>(c: &mut Chromosome, rng: &mut D, bound: usize) {
    let pos = rng.numpy_below(4);
    let distinct = if c.left == c.right { 1 } else { 2 };
    let fresh = |rng: &mut D| loop {
        let v = rng.numpy_below(bound) as u32;
        if v != c.left && v != c.right {
            return v;
        }
    };
    match pos {
        0 | 2 if bound <= distinct => {}
        0 => c.left = fresh(rng),
        2 => c.right = fresh(rng),
        _ => c.constraint = constraint(rng),
    }
}

/// DEAP's `selRoulette`: `k` draws from the individuals sorted by fitness (highest first,
/// stable), each the first whose running sum exceeds `u * total`; none when the total is 0.
fn roulette(pop: &[Chromosome], fit: &[f64], k: usize, rng: &mut impl Draws) -> Vec<Chromosome> {
    let total: f64 = fit.iter().sum();
    let mut order: Vec<usize> = (0..pop.len()).collect();
    order.sort_by(|&a, &b| fit[b].total_cmp(&fit[a]));
    let mut running = Vec::with_capacity(order.len());
    let mut sum = 0.0;
    for &i in &order {
        sum += fit[i];
        running.push(sum);
    }
    let mut chosen = Vec::with_capacity(k);
    for _ in 0..k {
        let u = rng.python_unit() * total;
        let at = running.partition_point(|&s| s <= u);
        if let Some(&i) = order.get(at) {
            chosen.push(pop[i]);
        }
    }
    chosen
}

fn score_all(book: &mut RuleBook, pop: &[Chromosome]) -> Result<Vec<f64>, LearnError> {
    pop.iter().map(|&c| book.fitness(c)).collect()
}

/// One generation of `runGA`: select, add new genes, cross, mutate.
fn next_generation(
    pop: &[Chromosome],
    fit: &[f64],
    book: &RuleBook,
    config: &GaConfig,
    rng: &mut impl Draws,
) -> Vec<Chromosome> {
    let keep = (pop.len() as f64 * config.keep_fraction).floor() as usize;
    let fresh = (config.population as f64 * (1.0 - config.keep_fraction / 2.0)).ceil() as usize;
    let mut offspring = roulette(pop, fit, keep, rng);
    let bound = book.last_rule_number();
    offspring.extend((0..fresh).map(|_| gene(rng, bound)));
    offspring.extend((0..fresh).map(|_| gene(rng, book.objects)));
    cross_pairs(&mut offspring, config.crossover_prob, rng);
    for c in offspring.iter_mut() {
        if rng.numpy_unit() < config.mutation_prob {
            mutate(c, rng, bound);
        }
    }
    offspring
}

/// Run the lab's GA on `demos`, its draws from the crate's [`Rng`] under `seed`.
pub fn run(
    demos: &Demos,
    config: &GaConfig,
    seed: u64,
    progress: &mut dyn FnMut(Progress),
) -> Result<SeedGaOutcome, LearnError> {
    run_with(demos, config, &mut Rng::new(seed), progress)
}

/// Run the lab's GA on `demos` with the lab's own random numbers: what its unmodified program
/// does after `np.random.seed(seed)` and `random.seed(seed)`.
pub fn run_lab_random(
    demos: &Demos,
    config: &GaConfig,
    seed: u32,
    progress: &mut dyn FnMut(Progress),
) -> Result<SeedGaOutcome, LearnError> {
    run_with(demos, config, &mut LabRandom::new(seed), progress)
}

fn run_with(
    demos: &Demos,
    config: &GaConfig,
    rng: &mut impl Draws,
    progress: &mut dyn FnMut(Progress),
) -> Result<SeedGaOutcome, LearnError> {
    config.check()?;
    let n = demos.objects();
    if n == 1 {
        return Ok(SeedGaOutcome {
            tree: Expr::Leaf(0),
            fitness: 0.0,
            rules: 1,
            evaluations: 0,
            population: 0,
        });
    }
    let mut book = RuleBook::new(demos, config);
    let bound = book.last_rule_number();
    let mut pop: Vec<Chromosome> = (0..config.population).map(|_| gene(rng, bound)).collect();
    let mut fit = score_all(&mut book, &pop)?;
    for generation in 0..config.generations {
        pop = next_generation(&pop, &fit, &book, config, rng);
        fit = score_all(&mut book, &pop)?;
        progress(Progress {
            step: generation + 1,
            total: config.generations,
            best_fitness: book.best().map_or(0.0, |b| b.1),
        });
    }
    let (id, fitness) = book.best().ok_or(LearnError::NothingLearned {
        method: "seed-ga",
        why: "no gene ever scored above 0: no pair of objects fits more good demonstrations \
              than it rejects bad ones (the lab's fitness subtracts the bad demonstrations a \
              rule rejects; give fewer bad demonstrations than good ones, or use --method infer)",
    })?;
    Ok(SeedGaOutcome {
        tree: book.decode(id),
        fitness,
        rules: book.len(),
        evaluations: book.evaluations(),
        population: pop.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(left: u32, constraint: Goal, right: u32) -> Chromosome {
        Chromosome {
            left,
            constraint,
            right,
        }
    }

    #[test]
    fn looks_follow_the_python_including_failed_spans() {
        let a = Look::object(2);
        let b = Look::object(4);
        let gone = Look::object(-1);
        assert_eq!(
            Look::combine(Goal::Then, a, b, false),
            Look {
                ok: true,
                lo: 2,
                hi: 4
            }
        );
        assert!(!Look::combine(Goal::Then, b, a, false).ok);
        assert!(
            !Look::combine(Goal::Then, a, b, true).ok,
            "duplicates never fit"
        );
        // OR with both present fails and keeps the plain min; with one present it is ok and
        // its span skips the -1.
        assert_eq!(
            Look::combine(Goal::Or, a, b, false),
            Look {
                ok: false,
                lo: 2,
                hi: 4
            }
        );
        assert_eq!(
            Look::combine(Goal::Or, gone, b, false),
            Look {
                ok: true,
                lo: 4,
                hi: 4
            }
        );
        // AND with a side missing fails and its span skips the -1.
        assert_eq!(
            Look::combine(Goal::And, gone, b, false),
            Look {
                ok: false,
                lo: 4,
                hi: 4
            }
        );
        assert_eq!(
            Look::combine(Goal::And, b, a, false),
            Look {
                ok: true,
                lo: 2,
                hi: 4
            }
        );
    }

    #[test]
    fn operators_draw_as_numpy_and_deap_do() {
        let mut rng = Rng::new(7);
        let (mut then, mut and) = (0, 0);
        let mut equal = 0;
        for _ in 0..4000 {
            let g = gene(&mut rng, 5);
            assert!(g.left < 5 && g.right < 5);
            equal += usize::from(g.left == g.right);
            then += usize::from(g.constraint == Goal::Then);
            and += usize::from(g.constraint == Goal::And);
        }
        assert!((1800..2200).contains(&then), "THEN half the time: {then}");
        assert!((850..1150).contains(&and), "AND a quarter: {and}");
        assert!(equal > 600, "left and right may be equal: {equal}");
        for _ in 0..2000 {
            let before = c(1, Goal::And, 3);
            let mut m = before;
            mutate(&mut m, &mut rng, 6);
            let changed = [m.left != 1, m.constraint != Goal::And, m.right != 3];
            assert!(changed.iter().filter(|x| **x).count() <= 1);
            assert!(
                m.left != 3 && m.right != 1,
                "a new number differs from both"
            );
        }
        let mut stuck = c(0, Goal::Then, 1);
        for _ in 0..50 {
            mutate(&mut stuck, &mut rng, 2);
        }
        assert_eq!((stuck.left, stuck.right), (0, 1), "no third number to draw");
    }

    #[test]
    fn roulette_is_deaps_and_picks_nothing_when_all_score_zero() {
        let pop = [
            c(0, Goal::Then, 1),
            c(1, Goal::Then, 2),
            c(2, Goal::Then, 3),
        ];
        let mut rng = Rng::new(1);
        assert!(roulette(&pop, &[0.0, 0.0, 0.0], 10, &mut rng).is_empty());
        let picked = roulette(&pop, &[0.0, 3.0, 1.0], 4000, &mut rng);
        assert_eq!(picked.len(), 4000);
        assert!(!picked.contains(&pop[0]), "fitness 0 is never picked");
        let second = picked.iter().filter(|&&p| p == pop[1]).count();
        assert!((2800..3200).contains(&second), "{second}");
    }
}
