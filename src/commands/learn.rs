//! `teamtree learn DEMOS.yaml`: learn a task tree from good and bad demonstrations (seed
//! chapter 6). The learned tree, in canonical notation, is the last line of standard output;
//! progress goes to standard error. With `--truth TREE --runs N`, learn under N seeds and report
//! how many trees accept exactly the complete sequences TREE accepts. With `--confirm` the
//! robot shows the tree and asks; `--execute SCENARIO` then runs it on the twin.

use std::io::BufRead;
use std::path::PathBuf;
use std::process::ExitCode;

use super::CliError;

use teamtree::demo::{execute, learn_and_confirm, unassembled, DemoError, LearnSettings};
use teamtree::run::live::Live;
use teamtree::run::{Line, Observer, Scenario};
use teamtree_learn::{compare_runs, learn, load_tree_file, Demos, GaConfig, Method};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LearnMethod {
    /// Constraint inference: the most specific tree that accepts every good and no bad
    /// demonstration (deterministic).
    Infer,
    /// The seed's genetic algorithm as the lab's public code runs it (its fitness subtracts
    /// the bad demonstrations a rule rejects; it needs fewer bad demonstrations than good ones).
    SeedGa,
    /// The genetic algorithm as the dissertation's text describes it (Algorithms 1 and 2,
    /// eq. 6.1/6.2 subtracting the bad demonstrations a rule fits).
    ThesisGa,
}

#[derive(Debug, Clone, clap::Args)]
pub struct LearnArgs {
    /// YAML file with `good:` (and optionally `bad:`) lists of object sequences.
    pub demos: PathBuf,
    /// Seed of the first run (each run is reproducible from its seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// GA generations (seed-ga, thesis-ga; default 20, the lab's).
    #[arg(long)]
    pub generations: Option<usize>,
    /// GA population (seed-ga, thesis-ga; default 1000, the lab's; seed-ga grows it to about
    /// 4.3 times that).
    #[arg(long)]
    pub population: Option<usize>,
    #[arg(long, value_enum, default_value_t = LearnMethod::Infer)]
    pub method: LearnMethod,
    /// thesis-ga: score 0 for chromosomes that miss a good demonstration (not in the seed).
    #[arg(long)]
    pub all_good: bool,
    /// seed-ga: draw as the lab's program does (numpy's and Python's Mersenne Twisters,
    /// `np.random.seed(s)` and `random.seed(s)` for each run's seed s): a run is then the
    /// unmodified program's own run of that seed, tree for tree.
    #[arg(long)]
    pub lab_random: bool,
    /// Ground-truth tree file (notation or YAML; `#` lines are comments) to compare with.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// With --truth: number of runs, seeds --seed, --seed + 1, ...
    #[arg(long, default_value_t = 1, requires = "truth")]
    pub runs: usize,
    /// Show the learned tree and ask (on standard input) whether it is the task; "yes" runs it
    /// with the team runtime (on the twin with --execute, else --agents on the abstract
    /// runtime), "no" learns again (the seed's GA, next seed), up to 3 times.
    #[arg(long, conflicts_with = "truth")]
    pub confirm: bool,
    /// With --confirm: before asking whether the tree is the task, ask up to this many
    /// questions: whether a good demonstration that looks like a mistake was one ("yes" leaves
    /// it out), then what tells the tree from another the demonstrations fit as well ("May I
    /// also do it in this order: ...?", each answer a new demonstration); the tree is learned
    /// again after each. 0: the seed's plain confirmation.
    #[arg(long, default_value_t = 2)]
    pub questions: usize,
    /// With --confirm: the team that executes the confirmed tree (names starting with "human"
    /// are simulated people).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "robot1,robot2",
        requires = "confirm"
    )]
    pub agents: Vec<String>,
    /// With --confirm: on "yes", run the learned tree on the twin in this scenario (its tree
    /// replaced by the learned one): robots and simulated people, progress lines and summary.
    #[arg(long, requires = "confirm", value_name = "SCENARIO")]
    pub execute: Option<PathBuf>,
    /// With --execute: what the task is, for "Please help me to ..." (default: the scenario's
    /// name).
    #[arg(long, requires = "execute")]
    pub task: Option<String>,
    /// Add the learned tree to a skills file as a new skill of this name (its objects are the
    /// demonstrations'), so that `ask` and a scenario's request can choose it.
    #[arg(long, value_name = "NAME", conflicts_with_all = ["truth", "confirm"])]
    pub as_skill: Option<String>,
    /// With --as-skill: the skills file to add it to (created when missing).
    #[arg(long, requires = "as_skill", default_value = "skills.yaml")]
    pub skills_file: PathBuf,
    /// With --as-skill: what the robot calls the skill ("Do you want the tabletop?"),
    /// comma-separated.
    #[arg(long, requires = "as_skill", value_delimiter = ',')]
    pub words: Vec<String>,
    /// With --as-skill: a short description, for the sentence-embedding score.
    #[arg(long, requires = "as_skill")]
    pub description: Option<String>,
    /// With --as-skill: an example request (repeat for more).
    #[arg(long = "example", requires = "as_skill")]
    pub examples: Vec<String>,
    /// One JSON document on standard output. Learning once: method, seed, good_accepted,
    /// good, bad_accepted, bad, language_size, fitness, tree. With --truth: method, first_seed,
    /// runs, correct, time_ms_mean, time_ms_max, wrong (seed and tree of each miss).
    #[arg(long, conflicts_with = "confirm")]
    pub json: bool,
    /// With --confirm: show the learned tree on the live view's page and take the answer
    /// from there (Yes / No, with the token printed on start) instead of standard input; with
    /// --execute the page then follows the run. Default address 127.0.0.1 on a free port.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:0", requires = "confirm")]
    pub serve: Option<std::net::SocketAddr>,
    /// With --serve: allow an address other than loopback.
    #[arg(long, requires = "serve")]
    pub serve_remote: bool,
}

/// Confirm, then execute (seed 6.3.2-6.3.3): show the tree, ask on standard input, and on
/// "yes" run it (on the twin with --execute, else on the abstract runtime); "no" learns again.
fn confirm_and_run(
    args: &LearnArgs,
    demos: &Demos,
    config: &GaConfig,
    first: Method,
) -> Result<ExitCode, CliError> {
    // Check the scenario before asking anything.
    let scenario = match &args.execute {
        Some(p) => Some(Scenario::load(p).map_err(CliError::input)?),
        None => None,
    };
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let settings = LearnSettings {
        method: first,
        config: config.clone(),
        seed: args.seed,
        tries: 3,
        questions: args.questions,
    };
    let mut live: Option<Live> = None;
    let mut ask = |tree: &teamtree_tree::Node, q: &str| -> Result<Option<String>, DemoError> {
        if let Some(addr) = args.serve {
            return ask_on_page(&mut live, addr, args.serve_remote, tree, q).map(Some);
        }
        let mut line = String::new();
        let n = input.read_line(&mut line).map_err(|e| DemoError::Io {
            path: "standard input".into(),
            reason: e.to_string(),
        })?;
        Ok((n > 0).then_some(line))
    };
    let mut say = |who: &str, text: &str| {
        if text.contains('\n') {
            println!("{text}");
        } else {
            println!("{who}: {text}");
        }
    };
    let confirmed =
        learn_and_confirm(demos, &settings, &mut ask, &mut say).map_err(CliError::input)?;
    let tree = &confirmed.learned.tree;
    let Some(scenario) = scenario else {
        let sim =
            super::simulate::SimulateArgs::for_tree(&tree.to_string(), &args.agents, args.seed);
        println!("robot: Alright, let's do it.");
        return super::simulate::run(&sim);
    };
    let task = match &args.task {
        Some(t) => format!("to {t}"),
        None => format!(
            "with the {}",
            scenario.file.name.clone().unwrap_or_else(|| "task".into())
        ),
    };
    println!("robot: Thank you. Please help me {task}.");
    println!("robot    runs {tree}");
    let mut console = Console;
    let observer: &mut dyn Observer = match live.as_mut() {
        Some(l) => l,
        None => &mut console,
    };
    let report = execute(&scenario, tree, None, observer).map_err(CliError::runtime)?;
    if let Some(l) = live.as_mut() {
        l.finish(report.completed, report.time_s, std::time::Duration::ZERO);
    }
    print!("{}", report.summary());
    let problems = unassembled(&scenario, &report);
    if problems.is_empty() {
        println!("assembled: every object at its target or, if unused, where it started");
        Ok(ExitCode::SUCCESS)
    } else {
        // The task was not done: exit 1, as a run that did not complete.
        eprintln!(
            "the learned tree ran in {} but the task is not assembled: {}",
            scenario.source,
            problems.join("; ")
        );
        Ok(ExitCode::from(1))
    }
}

/// The confirmation question on the live view's page (started at the first question), with
/// `tree` drawn: the page's answer.
fn ask_on_page(
    live: &mut Option<Live>,
    addr: std::net::SocketAddr,
    remote: bool,
    tree: &teamtree_tree::Node,
    question: &str,
) -> Result<String, DemoError> {
    let flat = std::sync::Arc::new(teamtree_tree::FlatTree::new(tree));
    let page = |reason: String| DemoError::Io {
        path: "the live view".into(),
        reason,
    };
    if live.is_none() {
        let l = Live::start(flat.clone(), addr, remote, 1.0, &[])
            .map_err(|e| page(e.to_string()))?
            .printing(true);
        eprintln!("live view: {}  token: {}", l.url(), l.token());
        *live = Some(l);
    }
    let l = live.as_mut().ok_or_else(|| page("did not start".into()))?;
    l.show_tree(flat);
    l.ask("robot", "the person", question).map_err(page)
}

/// Prints the run's progress lines.
struct Console;

impl Observer for Console {
    fn line(&mut self, line: &Line) {
        println!("{line}");
    }
}

/// `--as-skill`: the learned tree becomes a skill in `--skills-file`; returns (name, file).
fn add_as_skill(
    args: &LearnArgs,
    name: &str,
    tree: &teamtree_tree::Node,
) -> Result<(String, String), CliError> {
    let name = name.trim();
    if name.is_empty() {
        return Err("--as-skill needs a name".into());
    }
    let skill = teamtree_semantic::Skill {
        name: name.to_string(),
        tree: tree.clone(),
        words: args
            .words
            .iter()
            .map(|w| w.trim().to_string())
            .filter(|w| !w.is_empty())
            .collect(),
        description: args.description.clone(),
        examples: args.examples.clone(),
    };
    teamtree_semantic::add_skill_to_file(&args.skills_file, &skill).map_err(|e| match e {
        // The disk refused: the machine's failure, not the user's.
        teamtree_semantic::SemanticError::Write { .. } => CliError::runtime(e),
        e => CliError::input(e),
    })?;
    Ok((name.to_string(), args.skills_file.display().to_string()))
}

/// What the demonstrations leave open (`teamtree_learn::ambiguity`).
struct LeftOpen {
    /// Trees one change away that fit `demos` as well as the learned one.
    one_change: usize,
    /// The same within [`OPEN_CHANGES`] changes (the one-change ones included).
    within: usize,
    /// The order of objects that tells the learned tree from the nearest of them.
    question: Option<Vec<String>>,
}

/// How far from the learned tree other fitting trees are looked for.
const OPEN_CHANGES: usize = 2;

fn left_open(demos: &Demos, tree: &teamtree_learn::Expr) -> LeftOpen {
    let alternatives = teamtree_learn::ambiguity::alternatives_within(tree, demos, OPEN_CHANGES);
    let question = teamtree_learn::ambiguity::question_among(tree, &alternatives).map(|q| {
        q.sequence
            .iter()
            .map(|o| demos.alphabet.name(*o).to_string())
            .collect()
    });
    LeftOpen {
        one_change: alternatives.iter().filter(|a| a.changes == 1).count(),
        within: alternatives.len(),
        question,
    }
}

/// The good demonstration that looks like a mistake, for --json: index (from 0), narrower,
/// the tree without it.
fn suspect_json(demos: &Demos) -> serde_json::Value {
    match teamtree_learn::ambiguity::suspect(demos) {
        Some(s) => serde_json::json!({
            "index": s.index,
            "narrower": s.narrower,
            "tree": s.without.to_node(&demos.alphabet).to_string(),
        }),
        None => serde_json::Value::Null,
    }
}

pub fn run(args: &LearnArgs) -> Result<ExitCode, CliError> {
    let demos = Demos::load(&args.demos).map_err(CliError::input)?;
    let defaults = GaConfig::default();
    let config = GaConfig {
        generations: args.generations.unwrap_or(defaults.generations),
        population: args.population.unwrap_or(defaults.population),
        all_good_required: args.all_good,
        lab_random: args.lab_random,
        ..defaults
    };
    config.check().map_err(CliError::input)?;
    let method = match args.method {
        LearnMethod::Infer => Method::Infer,
        LearnMethod::SeedGa => Method::SeedGa,
        LearnMethod::ThesisGa => Method::ThesisGa,
    };
    if args.confirm {
        return confirm_and_run(args, &demos, &config, method);
    }
    match &args.truth {
        None => {
            let total = if method == Method::Infer {
                1
            } else {
                config.generations as u64
            };
            let pb = super::progress::bar(total, "learning");
            let learned = learn(&demos, method, &config, args.seed, &mut |p| {
                pb.set_position(p.step as u64);
                pb.set_message(format!("best fitness {}", p.best_fitness));
            })
            .map_err(CliError::input)?;
            pb.finish_and_clear();
            let open = left_open(&demos, &learned.expr);
            let added = match &args.as_skill {
                Some(name) => Some(add_as_skill(args, name, &learned.tree)?),
                None => None,
            };
            if args.json {
                let v = serde_json::json!({
                    "skill_added": added.as_ref().map(|(name, file)| serde_json::json!({"name": name, "file": file})),
                    "method": method.name(),
                    "seed": args.seed,
                    "good_accepted": learned.good_accepted,
                    "good": demos.good.len(),
                    "bad_accepted": learned.bad_accepted,
                    "bad": demos.bad.len(),
                    "language_size": learned.language_size,
                    "fitness": learned.fitness,
                    "tree": learned.tree.to_string(),
                    "alternatives": open.one_change,
                    "alternatives_within_two_changes": open.within,
                    "question": open.question,
                    "suspect": suspect_json(&demos),
                });
                println!("{v}");
                return Ok(ExitCode::SUCCESS);
            }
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
            if let Some((name, file)) = &added {
                println!("added skill '{name}' to {file}");
            }
            if let Some(s) = teamtree_learn::ambiguity::suspect(&demos) {
                println!(
                    "good demonstration {} looks like a mistake: without it the others fit a tree {:.0} times narrower that rejects it",
                    s.index + 1,
                    s.narrower
                );
            }
            if open.within > 0 {
                println!(
                    "{} other tree(s) one change away fit the demonstrations as well ({} within {OPEN_CHANGES} changes); to tell them apart, show or ask whether this order is right: {}",
                    open.one_change,
                    open.within,
                    open.question.as_ref().map(|q| q.join(", ")).unwrap_or_default()
                );
            }
            println!("{}", learned.tree);
        }
        Some(path) => {
            if args.runs == 0 {
                return Err("--runs must be at least 1".into());
            }
            let truth = load_tree_file(path).map_err(CliError::input)?;
            let pb = super::progress::bar(args.runs as u64, "runs");
            let report = compare_runs(
                &demos,
                &truth,
                method,
                &config,
                args.seed,
                args.runs,
                &mut |done, _| pb.set_position(done as u64),
            )
            .map_err(CliError::input)?;
            pb.finish_and_clear();
            let secs = report.total_time.as_secs_f64();
            if args.json {
                let v = serde_json::json!({
                    "method": method.name(),
                    "first_seed": args.seed,
                    "runs": report.runs,
                    "correct": report.correct,
                    "time_ms_mean": secs * 1000.0 / report.runs as f64,
                    "time_ms_max": report.max_time.as_secs_f64() * 1000.0,
                    "wrong": report.wrong.iter().map(|(seed, tree)| serde_json::json!({"seed": seed, "tree": tree.to_string()})).collect::<Vec<_>>(),
                });
                println!("{v}");
                return Ok(ExitCode::SUCCESS);
            }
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
    Ok(ExitCode::SUCCESS)
}
