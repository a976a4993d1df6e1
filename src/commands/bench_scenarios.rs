//! `teamtree bench scenarios`: the teamwork figures of the example scenarios on the twin —
//! task time of the whole team against the robots alone and the people alone (same seed),
//! idle time per agent, collisions per sub-task, and the twin's speed (simulated seconds per
//! wall second) per backend and camera mode; beside them the yardstick: the best makespan the
//! same agents could reach (exact search over assignments and orders, `~` where only a bound
//! was proven) and the team's efficiency (best / team).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use teamtree::run::{
    run_scenario, yardstick, AllocationMode, Backend, Observer, RunReport, Scenario,
};

struct Quiet;
impl Observer for Quiet {}

#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  teamtree bench scenarios --backend kinematic,mujoco\n  teamtree bench scenarios --allocation seed   # the seed's rule, for comparison"
)]
pub struct BenchScenariosArgs {
    /// Scenario files (default: every examples/*.scenario.yaml).
    pub scenarios: Vec<PathBuf>,
    /// Backends to measure.
    #[arg(long, value_delimiter = ',', default_value = "kinematic", value_parser = ["kinematic", "mujoco"])]
    pub backend: Vec<String>,
    /// Camera modes to measure (oracle: the intent system on true positions; target: told
    /// the hand's target after the notice delay).
    #[arg(long, value_delimiter = ',', default_value = "oracle", value_parser = ["oracle", "target"])]
    pub camera: Vec<String>,
    #[arg(long)]
    pub seed: Option<u64>,
    /// How robots choose what to claim: as each scenario says, `time` (by expected finish
    /// times) or `seed` (the seed's rule) for every scenario.
    #[arg(long, default_value = "scenario", value_parser = ["scenario", "time", "seed"])]
    pub allocation: String,
}

fn examples() -> Result<Vec<PathBuf>, String> {
    let dir = PathBuf::from("examples");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".scenario.yaml"))
        .collect();
    v.sort();
    Ok(v)
}

fn timed(s: &Scenario, seed: Option<u64>) -> Result<(RunReport, f64), String> {
    let wall = Instant::now();
    let r = run_scenario(s, seed, &mut Quiet).map_err(|e| e.to_string())?;
    Ok((r, wall.elapsed().as_secs_f64()))
}

fn time_of(r: &RunReport) -> String {
    if r.completed {
        format!("{:.2} s", r.time_s)
    } else {
        format!("unfinished ({:.0} s)", r.time_s)
    }
}

pub fn bench_scenarios(a: &BenchScenariosArgs) -> Result<ExitCode, String> {
    let files = if a.scenarios.is_empty() {
        examples()?
    } else {
        a.scenarios.clone()
    };
    let runs = files.len() * a.backend.len() * a.camera.len();
    let bar = ProgressBar::new(runs as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} [{elapsed}]")
            .map_err(|e| e.to_string())?,
    );
    let mut rows = Vec::new();
    for f in &files {
        let base = Scenario::load(f).map_err(|e| e.to_string())?;

        for backend in &a.backend {
            for camera in &a.camera {
                bar.set_message(format!("{} {backend} {camera}", f.display()));
                let mut s = base.clone();
                match a.allocation.as_str() {
                    "time" => s.file.allocation = AllocationMode::Time,
                    "seed" => s.file.allocation = AllocationMode::Seed,
                    _ => {}
                }
                s.file.backend = match backend.as_str() {
                    "mujoco" => Backend::Mujoco,
                    _ => Backend::Kinematic,
                };
                s.file.camera.mode = match camera.as_str() {
                    "target" => teamtree::run::CameraMode::Target,
                    _ => teamtree::run::CameraMode::Oracle,
                };
                let best = yardstick(&s).ok().map(|y| y.schedule);
                let (team, wall) = timed(&s, a.seed)?;
                let robots: Vec<String> = s
                    .file
                    .agents
                    .robots
                    .iter()
                    .map(|r| r.name.clone())
                    .collect();
                let humans: Vec<String> = s
                    .file
                    .agents
                    .humans
                    .iter()
                    .map(|h| h.name.clone())
                    .collect();
                let alone = |keep: &[String]| -> Result<String, String> {
                    if keep.is_empty() || s.file.request.is_some() {
                        return Ok("—".into());
                    }
                    let only = s.with_only(keep).map_err(|e| e.to_string())?;
                    Ok(time_of(&timed(&only, a.seed)?.0))
                };
                let idle = team
                    .agents
                    .iter()
                    .map(|g| format!("{} {:.1}", g.name, g.idle_s))
                    .collect::<Vec<_>>()
                    .join(", ");
                let subtasks = s.tree.behaviors.len().max(1);
                let (best_cell, efficiency) = match &best {
                    Some(b) => (
                        format!("{}{:.2} s", if b.exact { "" } else { "~" }, b.makespan),
                        if team.completed {
                            format!("{:.2}", b.makespan / team.time_s.max(1e-9))
                        } else {
                            "0".into()
                        },
                    ),
                    None => ("—".into(), "—".into()),
                };
                rows.push(format!(
                    "| {} | {backend} | {camera} | {} | {} | {} | {best_cell} | {efficiency} | {idle} | {} ({:.2}) | {} | {:.1}× |",
                    f.file_name()
                        .map(|n| n.to_string_lossy().trim_end_matches(".scenario.yaml").to_string())
                        .unwrap_or_else(|| team.name.clone()),
                    time_of(&team),
                    alone(&robots)?,
                    alone(&humans)?,
                    team.collisions.len(),
                    team.collisions.len() as f64 / subtasks as f64,
                    team.faults.len(),
                    team.time_s / wall.max(1e-9),
                ));
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    println!("| Scenario | Backend | Camera | Team | Robots alone | People alone | Best | Efficiency | Idle per agent (s) | Collisions (per sub-task) | Faults | Twin speed (sim s / wall s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!("{r}");
    }
    Ok(ExitCode::SUCCESS)
}
