//! `teamtree learn DEMOS.yaml`: learn a task tree from good and bad demonstrations (seed
//! chapter 6). The learned tree, in canonical notation, is the last line of standard output;
//! progress goes to standard error. With `--truth TREE --runs N`, learn under N seeds and report
//! how many trees accept exactly the complete sequences TREE accepts.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use teamtree_learn::{compare_runs, learn, load_tree_file, Demos, GaConfig, Method};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LearnMethod {
    /// Constraint inference: the most specific tree that accepts every good and no bad
    /// demonstration (deterministic).
    Infer,
    /// The seed's genetic algorithm (Algorithms 1 and 2, fitness eq. 6.1/6.2).
    SeedGa,
}

#[derive(Debug, Clone, clap::Args)]
pub struct LearnArgs {
    /// YAML file with `good:` (and optionally `bad:`) lists of object sequences.
    pub demos: PathBuf,
    /// Seed of the first run (each run is reproducible from its seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// GA generations (seed-ga; default 100).
    #[arg(long)]
    pub generations: Option<usize>,
    /// GA population (seed-ga; default 100).
    #[arg(long)]
    pub population: Option<usize>,
    #[arg(long, value_enum, default_value_t = LearnMethod::Infer)]
    pub method: LearnMethod,
    /// seed-ga: score 0 for chromosomes that miss a good demonstration (not in the seed).
    #[arg(long)]
    pub all_good: bool,
    /// Ground-truth tree file (notation or YAML; `#` lines are comments) to compare with.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// With --truth: number of runs, seeds --seed, --seed + 1, ...
    #[arg(long, default_value_t = 1, requires = "truth")]
    pub runs: usize,
    /// Show the learned tree and ask (on standard input) whether it is the task; "yes" runs it
    /// with the team runtime (--agents), "no" learns again (the seed's GA, next seed), up to 3 times.
    #[arg(long, conflicts_with = "truth")]
    pub confirm: bool,
    /// With --confirm: the team that executes the confirmed tree (names starting with "human"
    /// are simulated people).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "robot1,robot2",
        requires = "confirm"
    )]
    pub agents: Vec<String>,
}

/// Read one answer line and classify it; `None` at end of input.
fn ask(question: &str, input: &mut dyn std::io::BufRead) -> Result<Option<bool>, String> {
    for attempt in 0..2 {
        println!("robot: {question}");
        let mut line = String::new();
        let n = input
            .read_line(&mut line)
            .map_err(|e| format!("cannot read the answer: {e}"))?;
        if n == 0 {
            return Ok(None);
        }
        println!("person: {}", line.trim());
        match teamtree_semantic::classify_answer(line.trim()) {
            teamtree_semantic::Answer::Yes => return Ok(Some(true)),
            teamtree_semantic::Answer::No => return Ok(Some(false)),
            teamtree_semantic::Answer::Unknown if attempt == 0 => {
                println!("robot: Sorry, I did not understand. Please answer \"Yes\" or \"No\".")
            }
            teamtree_semantic::Answer::Unknown => {}
        }
    }
    Ok(Some(false))
}

/// Confirm, then execute (seed chapter 6): show the tree, ask, and run it or learn again.
fn confirm_and_run(
    args: &LearnArgs,
    demos: &Demos,
    config: &GaConfig,
    first: Method,
) -> Result<(), String> {
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let mut method = first;
    for attempt in 0..3u64 {
        let seed = args.seed.wrapping_add(attempt);
        let learned = learn(demos, method, config, seed, &mut |_| {}).map_err(|e| e.to_string())?;
        println!("learned ({}, seed {seed}):", method.name());
        print!("{}", teamtree_tree::render_ascii(&learned.tree));
        println!("{}", learned.tree);
        match ask(
            "Is this the task you showed me? Please answer \"Yes\" or \"No\".",
            &mut input,
        )? {
            Some(true) => {
                let sim = super::simulate::SimulateArgs::for_tree(
                    &learned.tree.to_string(),
                    &args.agents,
                    args.seed,
                );
                println!("robot: Alright, let's do it.");
                return super::simulate::run(&sim).map(|_| ());
            }
            Some(false) => {
                println!("robot: Let me think again.");
                method = Method::SeedGa;
            }
            None => return Err("no answer on standard input".into()),
        }
    }
    Err("no learned tree was confirmed after 3 tries".into())
}

fn bar(total: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(total);
    let style = ProgressStyle::with_template(&format!("{what} {{bar:40}} {{pos}}/{{len}} {{msg}}"))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    pb.set_style(style);
    pb
}

pub fn run(args: &LearnArgs) -> Result<(), String> {
    let demos = Demos::load(&args.demos).map_err(|e| e.to_string())?;
    let defaults = GaConfig::default();
    let config = GaConfig {
        generations: args.generations.unwrap_or(defaults.generations),
        population: args.population.unwrap_or(defaults.population),
        all_good_required: args.all_good,
        ..defaults
    };
    config.check().map_err(|e| e.to_string())?;
    let method = match args.method {
        LearnMethod::Infer => Method::Infer,
        LearnMethod::SeedGa => Method::SeedGa,
    };
    if args.confirm {
        return confirm_and_run(args, &demos, &config, method);
    }
    match &args.truth {
        None => {
            let total = if method == Method::SeedGa {
                config.generations as u64
            } else {
                1
            };
            let pb = bar(total, "learning");
            let learned = learn(&demos, method, &config, args.seed, &mut |p| {
                pb.set_position(p.step as u64);
                pb.set_message(format!("best fitness {}", p.best_fitness));
            })
            .map_err(|e| e.to_string())?;
            pb.finish_and_clear();
            println!("method: {}, seed {}", method.name(), args.seed);
            println!(
                "accepts {}/{} good and {}/{} bad demonstrations; {} complete sequences; fitness (eq. 6.1) {}",
                learned.good_accepted,
                demos.good.len(),
                learned.bad_accepted,
                demos.bad.len(),
                learned.language_size,
                learned.fitness
            );
            println!("{}", learned.tree);
        }
        Some(path) => {
            if args.runs == 0 {
                return Err("--runs must be at least 1".to_string());
            }
            let truth = load_tree_file(path).map_err(|e| e.to_string())?;
            let pb = bar(args.runs as u64, "runs");
            let report = compare_runs(
                &demos,
                &truth,
                method,
                &config,
                args.seed,
                args.runs,
                &mut |done, _| pb.set_position(done as u64),
            )
            .map_err(|e| e.to_string())?;
            pb.finish_and_clear();
            let secs = report.total_time.as_secs_f64();
            println!(
                "method: {}, seeds {}..{}",
                method.name(),
                args.seed,
                args.seed.wrapping_add(args.runs as u64)
            );
            println!(
                "time per run: mean {:.3} ms, max {:.3} ms",
                secs * 1000.0 / report.runs as f64,
                report.max_time.as_secs_f64() * 1000.0
            );
            for (seed, tree) in report.wrong.iter().take(5) {
                println!("seed {seed}: different language: {tree}");
            }
            if report.wrong.len() > 5 {
                println!("... and {} more", report.wrong.len() - 5);
            }
            println!(
                "{}/{} runs learned the language of {}",
                report.correct,
                report.runs,
                path.display()
            );
        }
    }
    Ok(())
}
