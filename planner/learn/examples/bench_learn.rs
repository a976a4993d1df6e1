//! The numbers for the report: Fig. 6.2 over 100 seeds per method, then how correctness and
//! time scale with objects and demonstrations on random truths.
//!
//! cargo run --release -p teamtree-learn --example bench_learn [-- --quick]

use std::path::PathBuf;

use teamtree_learn::bench::bench;
use teamtree_learn::{compare_runs, load_tree_file, Demos, GaConfig, Method};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let demos = Demos::load(&dir.join("fig6_2_demos.yaml"))?;
    let truth = load_tree_file(&dir.join("fig6_2_truth.tree"))?;
    let seed_ga = GaConfig::default();
    let all_good = GaConfig {
        all_good_required: true,
        ..GaConfig::default()
    };
    let variants: [(&str, Method, &GaConfig); 3] = [
        ("infer", Method::Infer, &seed_ga),
        ("seed-ga (eq. 6.1 as written)", Method::SeedGa, &seed_ga),
        ("seed-ga --all-good", Method::SeedGa, &all_good),
    ];
    println!("Fig. 6.2, seeds 0..100");
    println!(
        "{:<30} {:>8} {:>12} {:>12}",
        "method", "correct", "mean ms", "max ms"
    );
    for (name, method, cfg) in variants {
        let r = compare_runs(&demos, &truth, method, cfg, 0, 100, &mut |_, _| {})?;
        let mean = r.total_time.as_secs_f64() * 1000.0 / r.runs as f64;
        println!(
            "{name:<30} {:>5}/{:<3} {mean:>12.3} {:>12.3}",
            r.correct,
            r.runs,
            r.max_time.as_secs_f64() * 1000.0
        );
        let mut wrong: std::collections::BTreeMap<&str, usize> = Default::default();
        for (_, t) in &r.wrong {
            *wrong.entry(t.as_str()).or_default() += 1;
        }
        let mut wrong: Vec<_> = wrong.into_iter().collect();
        wrong.sort_by_key(|w| std::cmp::Reverse(w.1));
        for (t, n) in wrong.iter().take(3) {
            println!("    {n:>3} x {t}");
        }
    }
    println!();
    println!("Random truths (THEN 40 %, AND 40 %, OR 20 %); bad = good / 2");
    println!(
        "{:<20} {:>7} {:>5} {:>4} {:>8} {:>11} {:>10} {:>10}",
        "method", "objects", "good", "bad", "correct", "consistent", "mean ms", "max ms"
    );
    let trials_infer = if quick { 10 } else { 100 };
    let trials_ga = if quick { 5 } else { 20 };
    for objects in [6, 10, 15, 20] {
        for good in [3, 10, 30, 100] {
            let bad = good / 2;
            for (name, method, cfg, trials) in [
                ("infer", Method::Infer, &seed_ga, trials_infer),
                ("seed-ga --all-good", Method::SeedGa, &all_good, trials_ga),
            ] {
                let r = bench(
                    method,
                    cfg,
                    objects,
                    good,
                    bad,
                    trials,
                    1000 + objects as u64,
                )?;
                println!(
                    "{name:<20} {objects:>7} {good:>5} {bad:>4} {:>4}/{:<3} {:>7}/{:<3} {:>10.3} {:>10.3}",
                    r.correct,
                    r.trials,
                    r.consistent,
                    r.trials,
                    r.mean.as_secs_f64() * 1000.0,
                    r.max.as_secs_f64() * 1000.0
                );
            }
        }
    }
    Ok(())
}
