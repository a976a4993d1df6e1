//! The numbers for the report: Fig. 6.2 over 100 seeds per method, then the default method
//! against the lab's GA on random truths: few demonstrations, as many bad as good ones, a good
//! demonstration with a mistake, more objects.
//!
//! cargo run --release -p teamtree-learn --example bench_learn [-- --quick]

use std::path::PathBuf;

use teamtree_learn::bench::{bench, bench_asking, Case};
use teamtree_learn::{compare_runs, load_tree_file, Demos, GaConfig, Method};

fn fig6_2() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let demos = Demos::load(&dir.join("fig6_2_demos.yaml"))?;
    let truth = load_tree_file(&dir.join("fig6_2_truth.tree"))?;
    let lab = GaConfig::default();
    let all_good = GaConfig {
        all_good_required: true,
        ..GaConfig::default()
    };
    let variants: [(&str, Method, &GaConfig); 4] = [
        ("infer", Method::Infer, &lab),
        ("seed-ga (the lab's code)", Method::SeedGa, &lab),
        ("thesis-ga (eq. 6.1 as written)", Method::ThesisGa, &lab),
        ("thesis-ga --all-good", Method::ThesisGa, &all_good),
    ];
    println!("Fig. 6.2, seeds 0..100");
    println!(
        "{:<32} {:>8} {:>12} {:>12}",
        "method", "correct", "mean ms", "max ms"
    );
    for (name, method, cfg) in variants {
        let r = compare_runs(&demos, &truth, method, cfg, 0, 100, &mut |_, _| {})?;
        let mean = r.total_time.as_secs_f64() * 1000.0 / r.runs as f64;
        println!(
            "{name:<32} {:>5}/{:<3} {mean:>12.3} {:>12.3}",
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
    Ok(())
}

fn random_truths(quick: bool) -> Result<(), Box<dyn std::error::Error>> {
    let case = |objects, good, bad, noisy| Case {
        objects,
        good,
        bad,
        noisy,
    };
    let cases = [
        ("few demonstrations", case(6, 3, 1, 0)),
        ("more demonstrations", case(6, 10, 5, 0)),
        ("as many bad as good", case(6, 5, 5, 0)),
        ("one good with a mistake", case(6, 5, 2, 1)),
        ("two good with mistakes", case(6, 7, 2, 2)),
        ("10 objects", case(10, 10, 5, 0)),
        ("15 objects", case(15, 10, 5, 0)),
        ("20 objects", case(20, 30, 15, 0)),
    ];
    let trials = if quick { 10 } else { 50 };
    let lab = GaConfig::default();
    println!();
    println!("Random truths (THEN 40 %, AND 40 %, OR 20 %), {trials} trials per line");
    println!(
        "{:<24} {:<8} {:>4} {:>4} {:>5} {:>5} {:>8} {:>11} {:>8} {:>9} {:>9}",
        "case",
        "method",
        "obj",
        "good",
        "bad",
        "noisy",
        "correct",
        "consistent",
        "nothing",
        "mean ms",
        "max ms"
    );
    for (name, c) in cases {
        // infer, infer with the confirm step's question about a suspect demonstration
        // answered truthfully ("asked"), the lab's GA.
        for (label, method, asked) in [
            ("infer", Method::Infer, false),
            ("asked", Method::Infer, true),
            ("seed-ga", Method::SeedGa, false),
        ] {
            let seed = 1000 + c.objects as u64;
            let r = if asked {
                bench_asking(&lab, c, trials, seed)?
            } else {
                bench(method, &lab, c, trials, seed)?
            };
            println!(
                "{name:<24} {:<8} {:>4} {:>4} {:>5} {:>5} {:>4}/{:<3} {:>7}/{:<3} {:>8} {:>9.2} {:>9.2}",
                label,
                c.objects,
                c.good,
                c.bad,
                c.noisy,
                r.correct,
                r.trials,
                r.consistent,
                r.trials,
                r.failed,
                r.mean.as_secs_f64() * 1000.0,
                r.max.as_secs_f64() * 1000.0,
            );
        }
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    fig6_2()?;
    random_truths(quick)
}
