//! Learning a THEN/AND/OR task tree from good and bad demonstrations (seed chapter 6).
//!
//! A demonstration is the order in which a teacher placed the objects. Good ones are valid
//! complete executions; bad ones are invalid, complete or broken off part way. The learner
//! returns a tree (every leaf a `PLACE`) that the runtime executes as is.
//!
//! - [`language`]: what a tree accepts — complete sequences, prefixes (partial bad
//!   demonstrations), counting, enumerating and sampling its language, and [`same_language`].
//! - [`Method::Infer`] (the default, [`infer`]): constraint inference — the most specific tree
//!   (fewest complete sequences) accepting every good demonstration, then a local search that
//!   also rejects the bad ones.
//! - [`Method::SeedGa`] ([`seed_ga`]): the seed's GA as the lab's public code runs it, quirks
//!   included (its fitness subtracts the bad demonstrations a rule *rejects*); the one to
//!   compare with the seed's reported rates.
//! - [`Method::ThesisGa`] ([`thesis_ga`], [`chromosome`]): the GA as the dissertation's text
//!   describes it (Algorithms 1 and 2, eq. 6.1/6.2 with the bad demonstrations a rule *fits*
//!   subtracted, mirrored AND/OR genes merged, a fixed population).
//! - Every GA parameter is in [`GaConfig`]; its defaults are the lab's (population 1 000,
//!   20 generations, crossover 0.8, mutation 0.4).
//! - [`Demos`] reads DEMOS.yaml.
//! - [`compare_runs`]: learn under many seeds and count the trees with the truth's language.
//!
//! Every run is reproducible from its seed (a built-in xoshiro256** generator).

pub mod ambiguity;
pub mod bench;
pub mod chromosome;
mod demos;
mod error;
pub mod infer;
pub mod language;
pub mod mt19937;
pub mod seed_ga;
pub mod thesis_ga;

use std::time::{Duration, Instant};

pub use chromosome::{tree_fitness, GaConfig};
pub use demos::Demos;
pub use error::{DemoKind, LearnError};
pub use language::{
    accepts, accepts_prefix, count_language, enumerate_language, same_language, sample_language,
    Expr,
};
/// The workspace's one PRNG (`teamtree_hal::Rng`).
pub use teamtree_hal::Rng;
use teamtree_tree::Node;

/// Which learner to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Constraint inference plus local search (deterministic; the seed is not used).
    #[default]
    Infer,
    /// The seed's GA as the lab's code runs it ([`seed_ga`]).
    SeedGa,
    /// The GA as the dissertation's text describes it ([`thesis_ga`]).
    ThesisGa,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Infer => "infer",
            Method::SeedGa => "seed-ga",
            Method::ThesisGa => "thesis-ga",
        }
    }
}

/// Progress of a run: `step` of `total` (GA generations; one step for inference).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    pub step: usize,
    pub total: usize,
    /// Best fitness (eq. 6.1) so far.
    pub best_fitness: f64,
}

/// A learned tree and how it scores.
#[derive(Debug, Clone)]
pub struct Learned {
    pub tree: Node,
    pub expr: Expr,
    /// Eq. 6.1/6.2 under the run's [`GaConfig`] weights (for either method).
    pub fitness: f64,
    /// Good demonstrations accepted as complete sequences.
    pub good_accepted: usize,
    /// Bad demonstrations accepted (as a prefix of a complete sequence).
    pub bad_accepted: usize,
    /// Complete sequences the tree accepts.
    pub language_size: u128,
}

/// Learn a tree from `demos`.
pub fn learn(
    demos: &Demos,
    method: Method,
    config: &GaConfig,
    seed: u64,
    progress: &mut dyn FnMut(Progress),
) -> Result<Learned, LearnError> {
    config.check()?;
    let expr = match method {
        Method::Infer => {
            let e = infer::infer(demos);
            progress(Progress {
                step: 1,
                total: 1,
                best_fitness: tree_fitness(&e, demos, config),
            });
            e
        }
        Method::SeedGa if config.lab_random => {
            let seed = u32::try_from(seed).map_err(|_| LearnError::Config {
                name: "seed",
                value: seed.to_string(),
                why: "the lab's generators (--lab-random) take seeds below 2^32",
            })?;
            seed_ga::run_lab_random(demos, config, seed, progress)?.tree
        }
        Method::SeedGa => seed_ga::run(demos, config, seed, progress)?.tree,
        Method::ThesisGa => thesis_ga::run(demos, config, seed, progress)?.tree,
    };
    let (good_accepted, bad_accepted) = demos.score(&expr);
    Ok(Learned {
        tree: expr.to_node(&demos.alphabet),
        fitness: tree_fitness(&expr, demos, config),
        good_accepted,
        bad_accepted,
        language_size: expr.count(),
        expr,
    })
}

/// The outcome of [`compare_runs`].
#[derive(Debug, Clone)]
pub struct RunsReport {
    pub runs: usize,
    /// Runs whose tree accepts exactly the truth's complete sequences.
    pub correct: usize,
    /// Seeds of the runs that were not correct, with their trees (canonical notation).
    pub wrong: Vec<(u64, String)>,
    pub total_time: Duration,
    pub max_time: Duration,
}

/// Learn under seeds `first_seed..first_seed + runs` and compare each tree's language with
/// `truth`'s. `progress` gets `(runs done, runs)`.
pub fn compare_runs(
    demos: &Demos,
    truth: &Node,
    method: Method,
    config: &GaConfig,
    first_seed: u64,
    runs: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunsReport, LearnError> {
    let mut alphabet = demos.alphabet.clone();
    let truth = Expr::from_node(truth, &mut alphabet)?;
    let mut report = RunsReport {
        runs,
        correct: 0,
        wrong: Vec::new(),
        total_time: Duration::ZERO,
        max_time: Duration::ZERO,
    };
    for i in 0..runs {
        let seed = first_seed.wrapping_add(i as u64);
        let start = Instant::now();
        let learned = learn(demos, method, config, seed, &mut |_| {})?;
        let took = start.elapsed();
        report.total_time += took;
        report.max_time = report.max_time.max(took);
        if language::same_language_expr(&learned.expr, &truth) {
            report.correct += 1;
        } else {
            report.wrong.push((seed, learned.tree.to_string()));
        }
        progress(i + 1, runs);
    }
    Ok(report)
}

/// Read a tree file (notation or the YAML tree form) whose lines starting with `#` are
/// comments; line numbers in errors stay those of the file. `source_name` names it in errors.
pub fn parse_tree_file(text: &str, source_name: &str) -> Result<Node, LearnError> {
    let body: Vec<&str> = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with('#') {
                ""
            } else {
                l
            }
        })
        .collect();
    Ok(teamtree_tree::load(&body.join("\n"), source_name)?)
}

/// Read a tree file from disk (see [`parse_tree_file`]).
pub fn load_tree_file(path: &std::path::Path) -> Result<Node, LearnError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| LearnError::Io {
        path: name.clone(),
        source,
    })?;
    parse_tree_file(&text, &name)
}
