//! `teamtree study`: user studies of the team task (seed chapter 5): check a protocol, run a
//! participant's session (questionnaires on a web page, the robot's speeches and task runs
//! through the HAL and the twin), simulate participants, export CSV, analyse into the seed's
//! tables and charts.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use serde_json::json;
use teamtree::run::Backend;
use teamtree::study::TwinConductor;
use teamtree_study::analysis::{analyze, Data};
use teamtree_study::session::{record, Planned};
use teamtree_study::simulate::SimulatedParticipant;
use teamtree_study::web::{new_token, router, Desk};
use teamtree_study::{report, Session, Store, Study, StudyError};

use super::bench::print_json;
use super::CliError;

/// User studies: protocol, sessions, SQLite, CSV, statistics.
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "A study file (YAML) names the conditions and their order, the \
questionnaires (items on scales, subscales, reverse-scored items), the steps of a session, \
the variables derived from answers, and what the analysis reports: see \
examples/homophily.study.yaml (the seed's chapter 5) and examples/team_trust.study.yaml.\n\n\
Everything a session produces goes into one SQLite file per study (--db), one transaction \
per page: a crash loses at most the page being filled in, and `run --resume` goes on.\n\n\
Examples:\n  teamtree study check examples/homophily.study.yaml\n  \
teamtree study run examples/homophily.study.yaml --db homophily.db --participant P01\n  \
teamtree study simulate examples/homophily.study.yaml --db sim.db --participants 16\n  \
teamtree study analyze sim.db --out sim-report\n  teamtree study export sim.db --out sim-csv"
)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub command: StudyCommand,
}

#[derive(clap::Subcommand, Debug, Clone)]
pub enum StudyCommand {
    /// Check a study file; print its conditions, steps, subscales and analysis.
    Check(CheckArgs),
    /// One participant's session: pages on the web (or answers from a file), the robots'
    /// steps through the HAL and the twin; stored as it goes.
    Run(RunArgs),
    /// Simulated participants (answers drawn from the file's `simulate` model, seeded), with
    /// the task runs on the twin: the whole study before anyone is asked.
    Simulate(SimulateArgs),
    /// One row per participant (participants.csv) and per trial (trials.csv).
    Export(ExportArgs),
    /// The protocol's analysis: Markdown tables and SVG charts (Tables 5.4, 5.5; Fig. 5.3, 5.4).
    Analyze(AnalyzeArgs),
}

#[derive(clap::Args, Debug, Clone)]
pub struct CheckArgs {
    pub study: PathBuf,
    /// One JSON document: name, conditions, order, steps (per participant 0), subscales
    /// (name, items), questionnaires (id, items), analysis.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug, Clone)]
pub struct Robots {
    /// How robots speak: `text` (printed on standard error) or `audio` (espeak-ng on this
    /// computer's sound card).
    #[arg(long, default_value = "text", value_parser = ["text", "audio"])]
    pub speech: String,
    /// Run every task on this twin instead of the scenario's (`kinematic` is fast, `mujoco`
    /// has physics).
    #[arg(long, value_parser = ["kinematic", "mujoco"])]
    pub backend: Option<String>,
    /// Task runs use seed + 1000 * participant position + trial.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    pub study: PathBuf,
    /// The study's SQLite file (created on first use).
    #[arg(long)]
    pub db: PathBuf,
    /// The participant's code (letters, digits, '-', '_'; never a name).
    #[arg(long)]
    pub participant: String,
    /// Go on with a participant already in the file, at their first step not done.
    #[arg(long)]
    pub resume: bool,
    /// Where the participant's pages are served (the page's address is printed).
    #[arg(long, default_value = "127.0.0.1:8091")]
    pub serve: SocketAddr,
    /// Allow --serve on an address other than loopback (a tablet on the lab's network).
    #[arg(long)]
    pub serve_remote: bool,
    /// Answers from a YAML file instead of the page: `consent: yes`, then per questionnaire
    /// (`post`, or `trial@CONDITION` per trial) a map item -> answer, and `choice: {ID: option}`.
    #[arg(long)]
    pub answers: Option<PathBuf>,
    #[command(flatten)]
    pub robots: Robots,
    /// One JSON document at the end: code, conditions, steps, done, finished, runs.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug, Clone)]
pub struct SimulateArgs {
    pub study: PathBuf,
    #[arg(long)]
    pub db: PathBuf,
    #[arg(long, default_value_t = 16)]
    pub participants: usize,
    /// Codes are PREFIX01, PREFIX02, ...
    #[arg(long, default_value = "S")]
    pub prefix: String,
    #[command(flatten)]
    pub robots: Robots,
    /// One JSON document: participants, runs, db.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug, Clone)]
pub struct ExportArgs {
    pub db: PathBuf,
    /// Folder for participants.csv and trials.csv.
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
    /// One JSON document: files, participants.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug, Clone)]
pub struct AnalyzeArgs {
    pub db: PathBuf,
    /// Folder for report.md and the SVG charts (else the Markdown goes to standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The analysis as one JSON document (descriptives, reliability, one_sample, paired,
    /// correlations {variables, cells[i][j] {n, r, p}}, counts, agree, scatter); undefined
    /// figures are null.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &StudyArgs) -> Result<ExitCode, CliError> {
    match &a.command {
        StudyCommand::Check(a) => check(a),
        StudyCommand::Run(a) => session(a),
        StudyCommand::Simulate(a) => simulate(a),
        StudyCommand::Export(a) => export(a),
        StudyCommand::Analyze(a) => analyze_cmd(a),
    }
}

/// A study error, by whose it is: the file and the answers are input; the disk, the
/// database and the robots are the machine.
fn study_error(e: StudyError) -> CliError {
    match &e {
        StudyError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            CliError::input(e)
        }
        StudyError::Io { .. }
        | StudyError::Database { .. }
        | StudyError::Robot { .. }
        | StudyError::Token { .. } => CliError::runtime(e),
        _ => CliError::input(e),
    }
}

fn load(path: &Path) -> Result<(Study, String), CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| {
        study_error(StudyError::Io {
            path: path.display().to_string(),
            source,
        })
    })?;
    let study = Study::parse(&text, &path.display().to_string()).map_err(study_error)?;
    Ok((study, text))
}

fn check(a: &CheckArgs) -> Result<ExitCode, CliError> {
    let (study, _) = load(&a.study)?;
    let first = teamtree_study::protocol::order_for(&study, 0)
        .into_iter()
        .map(|k| study.conditions[k].id.clone())
        .collect::<Vec<_>>();
    let steps = teamtree_study::session::plan(&study, &first);
    if a.json {
        print_json(&json!({
            "name": study.name,
            "conditions": study.conditions.iter().map(|c| &c.id).collect::<Vec<_>>(),
            "order": study.order,
            "steps": steps,
            "subscales": study.subscales().iter().map(|(s, i)| json!({"name": s, "items": i})).collect::<Vec<_>>(),
            "questionnaires": study.questionnaires.iter().map(|q| json!({"id": q.id, "items": q.items.len()})).collect::<Vec<_>>(),
            "analysis": study.analysis,
        }))?;
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "{}: {} condition(s), order {:?}",
        study.name,
        study.conditions.len(),
        study.order
    );
    for c in &study.conditions {
        println!("  {} ({})", c.id, c.label);
    }
    println!("{} step(s) for participant 1:", steps.len());
    for s in &steps {
        println!("  {:>2}. {}", s.index + 1, describe(s));
    }
    for (s, items) in study.subscales() {
        println!("subscale {s}: {}", items.join(", "));
    }
    Ok(ExitCode::SUCCESS)
}

fn describe(s: &Planned) -> String {
    use teamtree_study::session::PlannedStep as P;
    let what = match &s.step {
        P::Consent(_) => "consent".to_string(),
        P::Questionnaire(q) => format!("questionnaire {q}"),
        P::Say(_) => "the robot speaks".to_string(),
        P::Task(_) => "the task".to_string(),
        P::Choice { id, .. } => format!("choice {id}"),
    };
    match &s.condition {
        Some(c) => format!("{what} ({c})"),
        None => what,
    }
}

fn conductor(study_file: &Path, r: &Robots, quiet: bool) -> Result<TwinConductor, CliError> {
    let speech: Arc<dyn teamtree_hal::Speech> = match r.speech.as_str() {
        "audio" => {
            let dir = std::env::temp_dir().join("teamtree-study-audio");
            std::fs::create_dir_all(&dir).map_err(CliError::runtime)?;
            Arc::new(
                teamtree_drivers::local_audio::LocalAudioSpeech::open(&dir)
                    .map_err(CliError::runtime)?,
            )
        }
        // A simulated study's speeches are logged (-v), not printed.
        _ if quiet => Arc::new(teamtree_drivers::speech::ConsoleSpeech::stdin(Box::new(
            |t| tracing::info!("says \"{t}\""),
        ))),
        _ => Arc::new(teamtree_drivers::speech::ConsoleSpeech::stdin(Box::new(
            |t| eprintln!("  \"{t}\""),
        ))),
    };
    let backend = match r.backend.as_deref() {
        Some("kinematic") => Some(Backend::Kinematic),
        Some(_) => Some(Backend::Mujoco),
        None => None,
    };
    let announce: Box<dyn Fn(&str) + Send> = if quiet {
        Box::new(|t| tracing::info!("{t}"))
    } else {
        Box::new(|t| eprintln!("[study] {t}"))
    };
    Ok(TwinConductor::new(
        speech, study_file, backend, r.seed, announce,
    ))
}

fn session(a: &RunArgs) -> Result<ExitCode, CliError> {
    let (study, text) = load(&a.study)?;
    let study = Arc::new(study);
    let store =
        Store::open_for(&a.db, &text, &a.study.display().to_string()).map_err(study_error)?;
    let participant = Session::start(&study, &store, &a.participant, a.resume)
        .map_err(study_error)?
        .participant;
    let mut robots = conductor(&a.study, &a.robots, false)?;
    let store = Arc::new(Mutex::new(store));
    let answers = match &a.answers {
        Some(p) => Some(answers_file(p)?),
        None => None,
    };
    // The pages are served whenever answers do not come from a file.
    let served = match answers {
        Some(_) => None,
        None => {
            let desk = Arc::new(Desk {
                study: study.clone(),
                store: store.clone(),
                participant: participant.clone(),
                token: new_token().map_err(study_error)?,
                farewell: Default::default(),
            });
            let server = teamtree_view::ViewServer::serve(
                router(desk.clone()),
                a.serve,
                a.serve_remote,
                desk.token.clone(),
            )
            .map_err(CliError::from)?;
            eprintln!(
                "participant {}: the pages are at http://{}{}",
                participant.code,
                server.addr,
                desk.path()
            );
            Some((server, desk))
        }
    };
    let s = Session::of(&study, participant.clone());
    let pb = super::progress::bar(
        s.steps.len() as u64,
        &format!("participant {}", participant.code),
    );
    loop {
        let next = {
            let st = store.lock().unwrap_or_else(|p| p.into_inner());
            pb.set_position(st.done_steps(&participant.code).map_err(study_error)?.len() as u64);
            s.next(&st).map_err(study_error)?
        };
        let Some(step) = next else { break };
        pb.set_message(describe(&step));
        if step.step.is_page() {
            match &answers {
                Some(file) => {
                    let form = from_file(file, &s, &step)?;
                    let mut st = store.lock().unwrap_or_else(|p| p.into_inner());
                    s.submit(&mut st, &step, &form).map_err(study_error)?;
                }
                // The page's handler stores the answers; look again soon.
                None => std::thread::sleep(Duration::from_millis(100)),
            }
            continue;
        }
        // The robots act without holding the store: the pages are served meanwhile.
        let vars = {
            let st = store.lock().unwrap_or_else(|p| p.into_inner());
            s.derived(&st).map_err(study_error)?
        };
        let done = pb
            .suspend(|| s.act(&step, &vars, &mut robots))
            .map_err(study_error)?;
        let mut st = store.lock().unwrap_or_else(|p| p.into_inner());
        record(&mut st, &participant.code, done).map_err(study_error)?;
    }
    pb.finish_and_clear();
    if let Some((_, desk)) = &served {
        // The last answer's page goes on to "Thank you": serve it before stopping.
        let until = std::time::Instant::now() + FAREWELL;
        while !desk.farewell.load(std::sync::atomic::Ordering::SeqCst)
            && std::time::Instant::now() < until
        {
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    let st = store.lock().unwrap_or_else(|p| p.into_inner());
    st.finish(&participant.code).map_err(study_error)?;
    let done = st.done_steps(&participant.code).map_err(study_error)?.len();
    let runs: Vec<_> = st
        .runs()
        .map_err(study_error)?
        .into_iter()
        .filter(|r| r.code == participant.code)
        .collect();
    if a.json {
        print_json(&json!({
            "code": participant.code,
            "conditions": participant.conditions,
            "steps": s.steps.len(),
            "done": done,
            "finished": true,
            "runs": runs.iter().map(|r| json!({
                "condition": r.condition, "completed": r.completed, "time_s": r.time_s,
                "idle_s": r.idle_s, "collisions": r.collisions, "faults": r.faults,
            })).collect::<Vec<_>>(),
        }))?;
    } else {
        println!(
            "participant {} finished: {done} step(s) stored in {}",
            participant.code,
            a.db.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// How long the pages stay up after the last answer, for the page that says thank you.
const FAREWELL: Duration = Duration::from_secs(10);

type AnswersFile = BTreeMap<String, serde_json::Value>;

fn answers_file(path: &Path) -> Result<AnswersFile, CliError> {
    let text = std::fs::read_to_string(path).map_err(CliError::input_in(format!(
        "cannot read {}",
        path.display()
    )))?;
    serde_saphyr::from_str(&text).map_err(CliError::input_in(path.display().to_string()))
}

/// A page's form from the answers file.
fn from_file(
    file: &AnswersFile,
    s: &Session<'_>,
    step: &Planned,
) -> Result<BTreeMap<String, String>, CliError> {
    use teamtree_study::session::PlannedStep as P;
    let text = |v: &serde_json::Value| match v {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Bool(true) => "yes".into(),
        other => other.to_string(),
    };
    let mut form = BTreeMap::new();
    let key = match &step.step {
        P::Consent(_) => {
            if let Some(v) = file.get("consent") {
                form.insert("consent".to_string(), text(v));
            }
            return Ok(form);
        }
        P::Questionnaire(q) => match &step.condition {
            Some(c) => format!("{q}@{c}"),
            None => q.clone(),
        },
        P::Choice { .. } => "choice".into(),
        _ => return Ok(form),
    };
    let Some(map) = file.get(&key).and_then(|v| v.as_object()) else {
        return Err(CliError::input(format!(
            "the answers file has no `{key}` for participant {}'s step {} ({})",
            s.participant.code,
            step.index + 1,
            describe(step)
        )));
    };
    for (k, v) in map {
        form.insert(k.clone(), text(v));
    }
    Ok(form)
}

fn simulate(a: &SimulateArgs) -> Result<ExitCode, CliError> {
    let (study, text) = load(&a.study)?;
    let mut store =
        Store::open_for(&a.db, &text, &a.study.display().to_string()).map_err(study_error)?;
    let mut robots = conductor(&a.study, &a.robots, true)?;
    let pb = super::progress::bar(a.participants as u64, "simulated participants");
    let width = a.participants.to_string().len().max(2);
    let mut codes = Vec::new();
    for k in 1..=a.participants {
        let code = format!("{}{k:0width$}", a.prefix);
        pb.set_message(code.clone());
        let s = Session::start(&study, &store, &code, false).map_err(study_error)?;
        let mut person = SimulatedParticipant::new(&study, a.robots.seed, &code);
        while let Some(step) = s.next(&store).map_err(study_error)? {
            if step.step.is_page() {
                let mut form = person.answer(&s, &step);
                form.insert("step".into(), step.index.to_string());
                s.submit(&mut store, &step, &form).map_err(study_error)?;
            } else {
                pb.suspend(|| s.perform(&mut store, &step, &mut robots))
                    .map_err(study_error)?;
            }
        }
        store.finish(&code).map_err(study_error)?;
        codes.push(code);
        pb.inc(1);
    }
    pb.finish_and_clear();
    let runs = store.runs().map_err(study_error)?.len();
    if a.json {
        print_json(&json!({"participants": codes, "runs": runs, "db": a.db}))?;
    } else {
        println!(
            "{} simulated participant(s), {runs} task run(s), stored in {}",
            codes.len(),
            a.db.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn export(a: &ExportArgs) -> Result<ExitCode, CliError> {
    let (store, study) = Store::open(&a.db).map_err(study_error)?;
    let data = Data::load(&store).map_err(study_error)?;
    let files = teamtree_study::export::write_csv(&study, &data, &a.out).map_err(study_error)?;
    if a.json {
        print_json(&json!({"files": files, "participants": data.participants.len()}))?;
    } else {
        for f in &files {
            println!("wrote {f}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn analyze_cmd(a: &AnalyzeArgs) -> Result<ExitCode, CliError> {
    let (store, study) = Store::open(&a.db).map_err(study_error)?;
    let data = Data::load(&store).map_err(study_error)?;
    let analysis = analyze(&study, &data).map_err(study_error)?;
    let md = report::markdown(&analysis);
    if let Some(dir) = &a.out {
        let write = |name: &str, body: &str| {
            let p = dir.join(name);
            std::fs::write(&p, body).map_err(|source| {
                study_error(StudyError::Io {
                    path: p.display().to_string(),
                    source,
                })
            })
        };
        std::fs::create_dir_all(dir).map_err(CliError::runtime)?;
        write("report.md", &md)?;
        for (name, svg) in report::charts(&analysis) {
            write(&name, &svg)?;
        }
        if !a.json {
            println!("wrote {}", dir.join("report.md").display());
        }
    }
    if a.json {
        print_json(&serde_json::to_value(&analysis).map_err(CliError::runtime)?)?;
    } else if a.out.is_none() {
        print!("{md}");
    }
    Ok(ExitCode::SUCCESS)
}
