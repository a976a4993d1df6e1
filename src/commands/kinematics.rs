//! CLI glue for the kinematics crate: `teamtree bench ik` (IK in the TRAC-IK protocol, plus the
//! Ruckig timing figures and one PLACE's duration against its lower bound).

use std::path::PathBuf;

/// Benchmark IK in the TRAC-IK protocol: random configurations within the joint limits, FK to a
/// pose, solve from the mid-limit seed with tolerance 1e-5 and a 5 ms timeout. Prints one line
/// per arm: success rate, and mean and median time over all attempts (failures count with the
/// time they took). Then the Ruckig timing cost per 7-DoF trajectory. Build with --release.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchIkArgs {
    /// URDF file to benchmark (every end-effector chain with 3 or more joints); Baxter's two
    /// arms when left out.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Random poses per arm.
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    /// Seed of the random poses (the same seed gives the same poses).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Skip the timing (Ruckig) benchmark.
    #[arg(long)]
    pub no_timing: bool,
    /// One JSON document on standard output: `ik` (chain, samples, successes,
    /// success_percent, mean_ms, median_ms), and unless --no-timing `timing` (chain, mode,
    /// samples, mean_ms, median_ms, mean_motion_s) and `place` (chain, rounded_s, rounded_lower_bound_s, along_path_s,
    /// waypoints_s, blended_s, lower_bound_s, blended_lower_bound_s).
    #[arg(long)]
    pub json: bool,
}

fn bar(total: u64) -> indicatif::ProgressBar {
    super::progress::bar(total, "bench ik")
}

/// Runs the benchmark and prints `ik <chain>: success <S>% mean <M> ms median <D> ms (<N> samples)`
/// per arm on stdout, with a progress bar on stderr.
pub fn bench_ik(args: &BenchIkArgs) -> Result<(), super::CliError> {
    // The model is the user's (--urdf) or the built-in one: what fails to load is input.
    let arms = teamtree_kinematics::bench::bench_arms(args.urdf.as_deref())
        .map_err(super::CliError::input)?
        .len() as u64;
    let pb = bar(arms * args.samples as u64);
    let mut done_before = 0u64;
    let mut last_chain = String::new();
    let mut progress = |chain: &str, done: usize, _total: usize| {
        if chain != last_chain {
            if !last_chain.is_empty() {
                done_before += args.samples as u64;
            }
            last_chain = chain.to_string();
            pb.set_message(format!("ik {chain}"));
        }
        pb.set_position(done_before + done as u64);
    };
    let lines =
        teamtree_kinematics::bench_ik(args.urdf.as_deref(), args.samples, args.seed, &mut progress)
            .map_err(super::CliError::runtime)?;
    pb.finish_and_clear();
    let mut doc = serde_json::json!({
        "ik": lines.iter().map(|l| serde_json::json!({
            "chain": l.chain,
            "samples": l.samples,
            "successes": l.successes,
            "success_percent": l.success_percent(),
            "mean_ms": l.mean_ms,
            "median_ms": l.median_ms,
        })).collect::<Vec<_>>(),
    });
    if !args.json {
        for line in &lines {
            println!("{line}");
        }
    }
    if !args.no_timing {
        let samples = args.samples.min(2_000);
        let pb = bar(arms * 2 * samples as u64);
        pb.set_message("timing");
        let mut n = 0u64;
        let mut progress = |_: &str, _: usize, _: usize| {
            n += 100.min(samples as u64);
            pb.set_position(n);
        };
        let lines = teamtree_kinematics::bench_timing(
            args.urdf.as_deref(),
            samples,
            args.seed,
            &mut progress,
        )
        .map_err(super::CliError::runtime)?;
        pb.finish_and_clear();
        let place = teamtree_kinematics::bench_place().map_err(super::CliError::runtime)?;
        if !args.json {
            for line in &lines {
                println!("{line}");
            }
            for line in &place {
                println!("{line}");
            }
        }
        doc["timing"] = lines
            .iter()
            .map(|l| {
                serde_json::json!({
                    "chain": l.chain,
                    "mode": l.mode,
                    "samples": l.samples,
                    "mean_ms": l.mean_ms,
                    "median_ms": l.median_ms,
                    "mean_motion_s": l.mean_motion_s,
                })
            })
            .collect();
        doc["place"] = place
            .iter()
            .map(|l| {
                serde_json::json!({
                    "chain": l.chain,
                    "rounded_s": l.rounded_s,
                    "rounded_lower_bound_s": l.rounded_lower_bound_s,
                    "along_path_s": l.along_path_s,
                    "waypoints_s": l.waypoints_s,
                    "blended_s": l.blended_s,
                    "lower_bound_s": l.lower_bound_s,
                    "blended_lower_bound_s": l.blended_lower_bound_s,
                })
            })
            .collect();
    }
    if args.json {
        super::bench::print_json(&doc)?;
    }
    Ok(())
}
