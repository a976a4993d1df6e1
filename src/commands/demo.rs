//! `teamtree demo SCENARIO --script SCRIPT --out DEMOS.yaml`: demonstration capture on the twin
//! (seed 6.3.1). The robot asks, the simulated person demonstrates, the robot records the order
//! it saw the objects move, and DEMOS.yaml comes out in the format `teamtree learn` reads.

use super::CliError;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use teamtree::demo::{capture, CaptureBackend, CaptureCamera, CaptureConfig, Kind, Script};
use teamtree::run::Scenario;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DemoBackend {
    /// The kinematic twin (no physics).
    Kinematic,
    /// The MuJoCo twin (physics; renders a camera).
    Mujoco,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DemoCamera {
    /// The twin's true object positions.
    Oracle,
    /// Color-blob tracking on frames the MuJoCo twin renders.
    Render,
}

/// Capture demonstrations on the twin: the robot asks, a simulated person demonstrates, the
/// robot records what it saw into DEMOS.yaml.
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "Examples:\n  teamtree demo examples/tabletop_demo.scenario.yaml --script examples/tabletop_demo.script.yaml --out demos.yaml\n  \
teamtree demo examples/tabletop_demo.scenario.yaml --script examples/tabletop_demo.script.yaml --out demos.yaml --backend mujoco --camera render\n  \
teamtree learn demos.yaml --confirm --execute examples/tabletop_demo.scenario.yaml"
)]
pub struct DemoArgs {
    /// The scenario (YAML): the table, the objects, their start poses and targets.
    pub scenario: PathBuf,
    /// What the simulated person demonstrates and answers (YAML).
    #[arg(long)]
    pub script: PathBuf,
    /// Where to write the demonstrations (the learner's DEMOS.yaml format).
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = DemoBackend::Kinematic)]
    pub backend: DemoBackend,
    #[arg(long, value_enum, default_value_t = DemoCamera::Oracle)]
    pub camera: DemoCamera,
    /// With --camera render: simulated seconds between frames.
    #[arg(long, default_value_t = 0.1)]
    pub frame_period: f64,
    /// With --camera render: the rendered image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "320x240", value_parser = parse_image)]
    pub image: (u32, u32),
    /// No progress lines, only the summary.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_image(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("'{s}' is not WIDTHxHEIGHT (e.g. 320x240)");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w == 0 || h == 0 || w > 4096 || h > 4096 {
        return Err(format!("{w}x{h} is outside 1..=4096 pixels a side"));
    }
    Ok((w, h))
}

pub fn run(a: &DemoArgs) -> Result<ExitCode, super::CliError> {
    let scenario = Scenario::load(&a.scenario)?;
    let objects: Vec<String> = scenario
        .file
        .objects
        .iter()
        .map(|o| o.name.clone())
        .collect();
    let name = scenario
        .file
        .name
        .clone()
        .unwrap_or_else(|| "do this task".into());
    let script = Script::load(&a.script, &objects, &name).map_err(CliError::input)?;
    let cfg = CaptureConfig {
        backend: match a.backend {
            DemoBackend::Kinematic => CaptureBackend::Kinematic,
            DemoBackend::Mujoco => CaptureBackend::Mujoco,
        },
        camera: match a.camera {
            DemoCamera::Oracle => CaptureCamera::Oracle,
            DemoCamera::Render => CaptureCamera::Render,
        },
        frame_period: a.frame_period,
        image: a.image,
        ..CaptureConfig::default()
    };
    let wall = Instant::now();
    let quiet = a.quiet;
    // One step per demonstration: it starts with the robot's "records ..." or "skips ...".
    let pb = super::progress::bar(script.demos.len() as u64, "demonstrations");
    let got = capture(&scenario, &script, &cfg, &mut |l| {
        let t = l.text.as_str();
        if l.agent == "robot" && (t.starts_with("records ") || t.starts_with("skips ")) {
            pb.inc(1);
            pb.set_message(t.to_string());
        }
        if !quiet {
            pb.suspend(|| println!("{l}"));
        }
    })
    .map_err(CliError::runtime)?;
    pb.finish_and_clear();
    let wall_s = wall.elapsed().as_secs_f64();
    let header = format!(
        "Demonstrations captured by `teamtree demo` on the {} twin ({}), from {} and {}.",
        match a.backend {
            DemoBackend::Kinematic => "kinematic",
            DemoBackend::Mujoco => "MuJoCo",
        },
        got.eye,
        a.scenario.display(),
        a.script.display()
    );
    let yaml = got.to_yaml(&header);
    std::fs::write(&a.out, &yaml).map_err(CliError::runtime_in(format!(
        "cannot write {}",
        a.out.display()
    )))?;
    for d in &got.demos {
        match &d.observed {
            None => println!(
                "demos[{}] {:<4} skipped (the person said no)",
                d.index, d.kind
            ),
            Some(o) => println!(
                "demos[{}] {:<4} seen [{}]{}; {:.1} s simulated, {:.2} s wall, {} looks",
                d.index,
                d.kind,
                o.join(", "),
                if *o == d.scripted {
                    " = the script"
                } else {
                    " DIFFERS from the script"
                },
                d.sim_s,
                d.wall_s,
                d.looks
            ),
        }
    }
    let good = got.sequences(Kind::Good).len();
    let bad = got.sequences(Kind::Bad).len();
    let skipped = got.demos.iter().filter(|d| d.observed.is_none()).count();
    println!(
        "wrote {}: {good} good, {bad} bad, {skipped} skipped ({:.2} s wall)",
        a.out.display(),
        wall_s
    );
    if good == 0 {
        eprintln!("error: no good demonstration was captured; `teamtree learn` needs one");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
