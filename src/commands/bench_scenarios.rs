//! `teamtree bench scenarios`: the teamwork figures of the example scenarios on the twin —
//! task time of the whole team against the robots alone and the people alone (same seed),
//! idle time per agent, collisions per sub-task, and the twin's speed (simulated seconds per
//! wall second) per backend and camera mode; beside them the yardstick: the best makespan the
//! same agents could reach (exact search over assignments and orders, `~` where only a bound
//! was proven) and the team's efficiency (best / team). The speed-up is the fastest of robots
//! alone and people alone over the team; the best speed-up the same over the yardstick: the
//! most that any allocation could gain with these agents' durations.

use super::CliError;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use teamtree::run::{
    run_scenario, yardstick, AllocationMode, Backend, Policy, Quiet, RunReport, Scenario,
};

#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  teamtree bench scenarios --backend kinematic,mujoco\n  teamtree bench scenarios --allocation seed   # the seed's rule, for comparison\n  teamtree bench scenarios --policy greedy,slow,stubborn   # every person as each of the seed's policies"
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
    /// The people's policies to measure: as each scenario says, or every person of every
    /// scenario greedy, slow or stubborn (the seed's three), a row each.
    #[arg(long, value_delimiter = ',', default_value = "scenario", value_parser = ["scenario", "greedy", "slow", "stubborn"])]
    pub policy: Vec<String>,
    /// One JSON document on standard output: `rows`, one per scenario, backend, camera and
    /// policy, with scenario, backend, camera, policy, team (and robots_alone, people_alone: `null` when
    /// there is no such run) as {completed, time_s}, best_s, best_exact, speedup and
    /// best_speedup (the fastest alone over the team, over the best), efficiency, idle_s
    /// (per agent), collisions, collisions_per_subtask, faults, twin_speed.
    #[arg(long)]
    pub json: bool,
}

fn examples() -> Result<Vec<PathBuf>, CliError> {
    let dir = PathBuf::from("examples");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(CliError::input_in(format!("cannot list {}", dir.display())))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".scenario.yaml"))
        .collect();
    v.sort();
    Ok(v)
}

/// The shorter of the completed runs alone (robots alone, people alone), seconds.
fn fastest_alone(runs: &[&Option<RunReport>]) -> Option<f64> {
    runs.iter()
        .filter_map(|r| r.as_ref().filter(|r| r.completed).map(|r| r.time_s))
        .reduce(f64::min)
}

fn timed(s: &Scenario, seed: Option<u64>) -> Result<(RunReport, f64), CliError> {
    let wall = Instant::now();
    let r = run_scenario(s, seed, &mut Quiet)?;
    Ok((r, wall.elapsed().as_secs_f64()))
}

fn run_json(r: &RunReport) -> serde_json::Value {
    serde_json::json!({ "completed": r.completed, "time_s": r.time_s })
}

fn time_of(r: &RunReport) -> String {
    if r.completed {
        format!("{:.2} s", r.time_s)
    } else {
        format!("unfinished ({:.0} s)", r.time_s)
    }
}

pub fn bench_scenarios(a: &BenchScenariosArgs) -> Result<ExitCode, CliError> {
    let files = if a.scenarios.is_empty() {
        examples()?
    } else {
        a.scenarios.clone()
    };
    let runs = files.len() * a.backend.len() * a.camera.len() * a.policy.len();
    let bar = super::progress::bar(runs as u64, "scenarios");
    let mut rows = Vec::new();
    let mut json_rows = Vec::new();
    for f in &files {
        let base = Scenario::load(f)?;
        for backend in &a.backend {
            for camera in &a.camera {
                for policy in &a.policy {
                    bar.set_message(format!("{} {backend} {camera} {policy}", f.display()));
                    let v = Variant {
                        backend,
                        camera,
                        policy,
                    };
                    let (json, row) = measure(f, &v.of(&base, &a.allocation), &v, a.seed)?;
                    json_rows.push(json);
                    rows.push(row);
                    bar.inc(1);
                }
            }
        }
    }
    bar.finish_and_clear();
    if a.json {
        super::bench::print_json(&serde_json::json!({ "rows": json_rows }))?;
        return Ok(ExitCode::SUCCESS);
    }
    println!("| Scenario | Backend | Camera | Policy | Team | Robots alone | People alone | Best | Efficiency | Speed-up | Best speed-up | Idle per agent (s) | Collisions (per sub-task) | Faults | Twin speed (sim s / wall s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!("{r}");
    }
    Ok(ExitCode::SUCCESS)
}

/// One measured setting of a scenario: backend, camera mode and the people's policy.
struct Variant<'a> {
    backend: &'a str,
    camera: &'a str,
    policy: &'a str,
}

impl Variant<'_> {
    /// `base` on this setting, with `allocation` (`scenario`: as it says).
    fn of(&self, base: &Scenario, allocation: &str) -> Scenario {
        let mut s = base.clone();
        match allocation {
            "time" => s.file.allocation = AllocationMode::Time,
            "seed" => s.file.allocation = AllocationMode::Seed,
            _ => {}
        }
        s.file.backend = match self.backend {
            "mujoco" => Backend::Mujoco,
            _ => Backend::Kinematic,
        };
        s.file.camera.mode = match self.camera {
            "target" => teamtree::run::CameraMode::Target,
            _ => teamtree::run::CameraMode::Oracle,
        };
        let policy = match self.policy {
            "greedy" => Some(Policy::Greedy),
            "slow" => Some(Policy::Slow),
            "stubborn" => Some(Policy::Stubborn),
            _ => None,
        };
        for h in s.file.agents.humans.iter_mut() {
            h.policy = policy.unwrap_or(h.policy);
        }
        s
    }
}

/// The team, robots alone, people alone and the yardstick of `s`: its JSON row and table row.
fn measure(
    f: &std::path::Path,
    s: &Scenario,
    v: &Variant,
    seed: Option<u64>,
) -> Result<(serde_json::Value, String), CliError> {
    let best = yardstick(s).ok().map(|y| y.schedule);
    let (team, wall) = timed(s, seed)?;
    let alone = |keep: &[String]| -> Result<Option<RunReport>, CliError> {
        if keep.is_empty() || s.file.request.is_some() {
            return Ok(None);
        }
        let only = s.with_only(keep)?;
        Ok(Some(timed(&only, seed)?.0))
    };
    let robots_alone = alone(&s.file.agents.robot_names())?;
    let people_alone = alone(&s.file.agents.human_names())?;
    let cell = |r: &Option<RunReport>| r.as_ref().map_or("—".into(), time_of);
    let idle = team
        .agents
        .iter()
        .map(|g| format!("{} {:.1}", g.name, g.idle_s))
        .collect::<Vec<_>>()
        .join(", ");
    let subtasks = s.tree.behaviors.len().max(1);
    let efficiency = best.as_ref().map(|b| {
        if team.completed {
            b.makespan / team.time_s.max(1e-9)
        } else {
            0.0
        }
    });
    let best_cell = best.as_ref().map_or("—".into(), |b| {
        format!("{}{:.2} s", if b.exact { "" } else { "~" }, b.makespan)
    });
    let alone_s = fastest_alone(&[&robots_alone, &people_alone]);
    let speedup = alone_s
        .filter(|_| team.completed)
        .map(|x| x / team.time_s.max(1e-9));
    let best_speedup = alone_s
        .zip(best.as_ref())
        .map(|(x, b)| x / b.makespan.max(1e-9));
    let times = |x: Option<f64>| x.map_or("—".into(), |v| format!("{v:.2}×"));
    let name = f
        .file_name()
        .map(|n| {
            n.to_string_lossy()
                .trim_end_matches(".scenario.yaml")
                .to_string()
        })
        .unwrap_or_else(|| team.name.clone());
    let json = serde_json::json!({
        "scenario": name,
        "backend": v.backend,
        "camera": v.camera,
        "policy": v.policy,
        "team": run_json(&team),
        "robots_alone": robots_alone.as_ref().map(run_json),
        "people_alone": people_alone.as_ref().map(run_json),
        "best_s": best.as_ref().map(|b| b.makespan),
        "best_exact": best.as_ref().map(|b| b.exact),
        "speedup": speedup,
        "best_speedup": best_speedup,
        "efficiency": efficiency,
        "idle_s": team.agents.iter().map(|g| (g.name.clone(), g.idle_s)).collect::<std::collections::BTreeMap<_, _>>(),
        "collisions": team.collisions.len(),
        "collisions_per_subtask": team.collisions.len() as f64 / subtasks as f64,
        "faults": team.faults.len(),
        "twin_speed": team.time_s / wall.max(1e-9),
    });
    let row = format!(
        "| {name} | {} | {} | {} | {} | {} | {} | {best_cell} | {} | {} | {} | {idle} | {} ({:.2}) | {} | {:.1}× |",
        v.backend,
        v.camera,
        v.policy,
        time_of(&team),
        cell(&robots_alone),
        cell(&people_alone),
        efficiency.map_or("—".into(), |e| format!("{e:.2}")),
        times(speedup),
        times(best_speedup),
        team.collisions.len(),
        team.collisions.len() as f64 / subtasks as f64,
        team.faults.len(),
        team.time_s / wall.max(1e-9),
    );
    Ok((json, row))
}
