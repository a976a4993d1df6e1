//! `teamtree bench perception` and `teamtree bench intent`: per-frame perception timing on
//! synthetic frames, and intent inference over simulated reaches (straight lines, or on the
//! MuJoCo twin with `--twin`).

mod twin_reach;

use super::CliError;
use std::process::ExitCode;

use teamtree_intent::reach::{run_reaches, ReachConfig};
use teamtree_intent::IntentConfig;
use teamtree_perception::bench::{bench_all, set_opencv_threads};
use teamtree_perception::HandConfig;

/// Hand detection, color-blob tracking and ArUco per frame. Build with --release.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchPerceptionArgs {
    /// Frame sizes, WIDTHxHEIGHT.
    #[arg(long, value_delimiter = ',', default_value = "640x480,1920x1080")]
    pub sizes: Vec<String>,
    /// Frames timed per pipeline and size.
    #[arg(long, default_value_t = 200)]
    pub frames: usize,
    /// OpenCV threads (the goals are for one core).
    #[arg(long, default_value_t = 1)]
    pub threads: i32,
    /// Hand detection on an image shrunk by this factor.
    #[arg(long, default_value_t = 1)]
    pub downscale: u32,
    /// One JSON document on standard output: threads, frames and `pipelines`, one per
    /// pipeline and size with pipeline, width, height, frames, median_ms, p90_ms, mean_ms.
    #[arg(long)]
    pub json: bool,
}

/// How often and how early the intent system infers the right object.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchIntentArgs {
    /// Hand noise levels (metres, one sigma), one line each.
    #[arg(long, value_delimiter = ',', default_value = "0,0.005,0.01,0.02,0.03")]
    pub noise: Vec<f64>,
    #[arg(long, default_value_t = 100)]
    pub reaches: usize,
    /// Hand samples (frames) along each reach.
    #[arg(long, default_value_t = 30)]
    pub samples: usize,
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Started needs a Chance lead of at least this.
    #[arg(long, default_value_t = IntentConfig::default().started_lead)]
    pub started_lead: u32,
    /// Started needs a SimScore of at least this.
    #[arg(long, default_value_t = IntentConfig::default().started_sim)]
    pub started_sim: f64,
    /// Reach on the MuJoCo twin: the simulated person's hand moves at --hand-speed to a random
    /// one of 4-6 objects; the tracker gets its position every camera frame (--noise and
    /// --samples do not apply).
    #[arg(long)]
    pub twin: bool,
    /// With --twin: the hand position comes from the rendered camera through the hand
    /// detector (depth + intrinsics + camera pose), not from the twin's truth.
    #[arg(long, requires = "twin")]
    pub render: bool,
    /// With --twin: hand speed, m/s.
    #[arg(long, default_value_t = 0.5)]
    pub hand_speed: f64,
    /// With --twin: camera frames per second.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// With --twin --render: camera resolution, WIDTHxHEIGHT.
    #[arg(long, default_value = "320x240")]
    pub camera: String,
    /// One JSON document on standard output: `runs`, one per noise level (or one with
    /// --twin: source, hand_speed, fps, frames, hand_frames, wall_s besides), with reaches,
    /// correct, wrong, none, median_fraction, p90_fraction, mean_fraction (`null` when none
    /// was right).
    #[arg(long)]
    pub json: bool,
}

fn summary_json(s: &teamtree_intent::reach::ReachSummary) -> serde_json::Value {
    serde_json::json!({
        "reaches": s.reaches,
        "correct": s.correct,
        "wrong": s.wrong,
        "none": s.none,
        "median_fraction": s.median_fraction,
        "p90_fraction": s.p90_fraction,
        "mean_fraction": s.mean_fraction,
    })
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--sizes: '{s}' is not WIDTHxHEIGHT");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w < 64 || h < 64 {
        return Err(format!("--sizes: '{s}' is smaller than 64x64"));
    }
    Ok((w, h))
}

pub fn bench_perception(a: &BenchPerceptionArgs) -> Result<ExitCode, CliError> {
    let sizes = a
        .sizes
        .iter()
        .map(|s| parse_size(s))
        .collect::<Result<Vec<_>, _>>()?;
    set_opencv_threads(a.threads).map_err(CliError::runtime)?;
    let hand = HandConfig {
        downscale: a.downscale,
        ..HandConfig::default()
    };
    if !a.json {
        println!("OpenCV threads {}, {} frames each", a.threads, a.frames);
    }
    let mut pipelines = Vec::new();
    for (w, h) in sizes {
        for f in bench_all(w, h, a.frames.max(1), hand.clone()).map_err(CliError::runtime)? {
            pipelines.push(serde_json::json!({
                "pipeline": f.pipeline,
                "width": f.width,
                "height": f.height,
                "frames": f.frames,
                "median_ms": f.median_ms,
                "p90_ms": f.p90_ms,
                "mean_ms": f.mean_ms,
            }));
            if a.json {
                continue;
            }
            println!(
                "perception {:<9} {}x{}: median {:.3} ms, p90 {:.3} ms, mean {:.3} ms",
                f.pipeline, f.width, f.height, f.median_ms, f.p90_ms, f.mean_ms
            );
        }
    }
    if a.json {
        super::bench::print_json(&serde_json::json!({
            "threads": a.threads,
            "frames": a.frames,
            "pipelines": pipelines,
        }))?;
    }
    Ok(ExitCode::SUCCESS)
}

pub fn bench_intent(a: &BenchIntentArgs) -> Result<ExitCode, CliError> {
    let intent = IntentConfig {
        started_lead: a.started_lead,
        started_sim: a.started_sim,
        ..IntentConfig::default()
    };
    if a.twin {
        return bench_intent_twin(a, intent);
    }
    let mut runs = Vec::new();
    for &noise in &a.noise {
        if !(noise.is_finite() && noise >= 0.0) {
            return Err(format!("--noise: {noise} is not a non-negative number").into());
        }
        let cfg = ReachConfig {
            reaches: a.reaches,
            samples: a.samples,
            seed: a.seed,
            noise,
            ..ReachConfig::default()
        };
        let (s, _) = run_reaches(&cfg, intent).map_err(CliError::runtime)?;
        let mut run = summary_json(&s);
        run["noise_m"] = serde_json::json!(noise);
        runs.push(run);
        if a.json {
            continue;
        }
        let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
        println!(
            "intent noise {noise} m: {}/{} right, {} wrong, {} none; reach covered when inferred: median {}, p90 {}, mean {}",
            s.correct,
            s.reaches,
            s.wrong,
            s.none,
            f(s.median_fraction),
            f(s.p90_fraction),
            f(s.mean_fraction)
        );
    }
    if a.json {
        super::bench::print_json(&serde_json::json!({ "runs": runs }))?;
    }
    Ok(ExitCode::SUCCESS)
}

fn bench_intent_twin(a: &BenchIntentArgs, intent: IntentConfig) -> Result<ExitCode, CliError> {
    let (width, height) = parse_size(&a.camera).map_err(|e| e.replace("--sizes", "--camera"))?;
    let cfg = twin_reach::TwinReachConfig {
        reaches: a.reaches,
        seed: a.seed,
        hand_speed: a.hand_speed,
        fps: a.fps,
        render: a.render,
        width,
        height,
        ..twin_reach::TwinReachConfig::default()
    };
    let bar = super::progress::bar(a.reaches as u64, "twin reaches");
    let (outcomes, wall) = twin_reach::run_twin_reaches(&cfg, intent, &bar)?;
    bar.finish_and_clear();
    let s = twin_reach::summarize(&outcomes);
    let frames: usize = outcomes.iter().map(|o| o.frames).sum();
    let hand_frames: usize = outcomes.iter().map(|o| o.hand_frames).sum();
    let source = if a.render {
        format!("rendered {width}x{height} camera + hand detector")
    } else {
        "true hand position".to_string()
    };
    if a.json {
        let mut run = summary_json(&s);
        for (k, v) in [
            ("source", serde_json::json!(source)),
            ("hand_speed", serde_json::json!(a.hand_speed)),
            ("fps", serde_json::json!(a.fps)),
            ("frames", serde_json::json!(frames)),
            ("hand_frames", serde_json::json!(hand_frames)),
            ("wall_s", serde_json::json!(wall.as_secs_f64())),
        ] {
            run[k] = v;
        }
        super::bench::print_json(&serde_json::json!({ "runs": [run] }))?;
        return Ok(ExitCode::SUCCESS);
    }
    let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
    println!(
        "intent twin ({source}, hand {} m/s, {} fps): {}/{} right, {} wrong, {} none; reach covered when inferred: median {}, p90 {}, mean {}; hand found in {hand_frames}/{frames} frames; wall {:.1} s",
        a.hand_speed,
        a.fps,
        s.correct,
        s.reaches,
        s.wrong,
        s.none,
        f(s.median_fraction),
        f(s.p90_fraction),
        f(s.mean_fraction),
        wall.as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
