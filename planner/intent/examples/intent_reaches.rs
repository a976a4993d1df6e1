//! How often and how early the intent system infers the right object over simulated reaches.
//!
//! `cargo run --release -p teamtree-intent --example intent_reaches [noise_m] [reaches] [seed] [started_lead] [started_sim]`

use teamtree_intent::reach::{run_reaches, ReachConfig};
use teamtree_intent::IntentConfig;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, what: &str, default: f64| -> f64 {
        match args.get(i) {
            None => default,
            Some(s) => s.parse().unwrap_or_else(|_| {
                eprintln!("argument {} ({what}): '{s}' is not a number", i + 1);
                std::process::exit(2)
            }),
        }
    };
    let base = ReachConfig::default();
    let noises: Vec<f64> = if args.is_empty() {
        vec![0.0, 0.005, 0.01, 0.02, 0.03]
    } else {
        vec![num(0, "noise", base.noise)]
    };
    let cfg = ReachConfig {
        reaches: num(1, "reaches", base.reaches as f64) as usize,
        seed: num(2, "seed", base.seed as f64) as u64,
        ..base
    };
    let d = IntentConfig::default();
    let intent = IntentConfig {
        started_lead: num(3, "started_lead", d.started_lead as f64) as u32,
        started_sim: num(4, "started_sim", d.started_sim),
        ..d
    };
    println!(
        "{} reaches, {}-{} objects, {} samples a reach, started_lead {}, started_sim {}, min_travel {} m",
        cfg.reaches, cfg.min_objects, cfg.max_objects, cfg.samples, intent.started_lead,
        intent.started_sim, intent.min_travel
    );
    println!("noise_m  correct  wrong  none  median_frac  p90_frac  mean_frac");
    for noise in noises {
        let c = ReachConfig { noise, ..cfg };
        match run_reaches(&c, intent) {
            Ok((s, _)) => {
                let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
                println!(
                    "{noise:<8} {:<8} {:<6} {:<5} {:<12} {:<9} {}",
                    s.correct,
                    s.wrong,
                    s.none,
                    f(s.median_fraction),
                    f(s.p90_fraction),
                    f(s.mean_fraction)
                );
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(2)
            }
        }
    }
}
