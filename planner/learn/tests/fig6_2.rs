//! The seed's Fig. 6.2 experiment, from the files shipped in `examples/`.

use std::path::PathBuf;

use teamtree_learn::{compare_runs, learn, load_tree_file, same_language, Demos, GaConfig, Method};

fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn fig62() -> (Demos, teamtree_tree::Node) {
    let demos = match Demos::load(&example("fig6_2_demos.yaml")) {
        Ok(d) => d,
        Err(e) => panic!("{e}"),
    };
    let truth = match load_tree_file(&example("fig6_2_truth.tree")) {
        Ok(t) => t,
        Err(e) => panic!("{e}"),
    };
    (demos, truth)
}

#[test]
fn shipped_files_hold_the_seed_experiment() {
    let (demos, truth) = fig62();
    assert_eq!(
        (demos.good.len(), demos.bad.len(), demos.objects()),
        (3, 2, 6)
    );
    assert_eq!(teamtree_learn::count_language(&truth).ok(), Some(8));
    for g in &demos.good {
        assert!(truth_accepts(&truth, &demos, g), "good {g:?}");
    }
    for b in &demos.bad {
        let names: Vec<&str> = b.iter().map(|&o| demos.alphabet.name(o)).collect();
        assert_eq!(
            teamtree_learn::accepts_prefix(&truth, &names).ok(),
            Some(false),
            "bad {names:?}"
        );
    }
}

fn truth_accepts(truth: &teamtree_tree::Node, demos: &Demos, seq: &[u8]) -> bool {
    let names: Vec<&str> = seq.iter().map(|&o| demos.alphabet.name(o)).collect();
    teamtree_learn::accepts(truth, &names).unwrap_or(false)
}

#[test]
fn inference_learns_the_truth_language() {
    let (demos, truth) = fig62();
    let learned = match learn(&demos, Method::Infer, &GaConfig::default(), 0, &mut |_| {}) {
        Ok(l) => l,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(
        same_language(&learned.tree, &truth).ok(),
        Some(true),
        "{}",
        learned.tree
    );
    assert_eq!(
        (
            learned.good_accepted,
            learned.bad_accepted,
            learned.language_size
        ),
        (3, 0, 8)
    );
    // ((2 + 2) * 4 + 2) * 4 = 72 per good demonstration.
    assert_eq!(learned.fitness, 216.0);
}

#[test]
fn every_method_is_checked_against_the_truth_language_over_fixed_seeds() {
    let (demos, truth) = fig62();
    let runs = |method, cfg: &GaConfig, n| match compare_runs(
        &demos,
        &truth,
        method,
        cfg,
        0,
        n,
        &mut |_, _| {},
    ) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let infer = runs(Method::Infer, &GaConfig::default(), 5);
    assert_eq!(
        (infer.correct, infer.runs),
        (5, 5),
        "wrong: {:?}",
        infer.wrong
    );
    // The seed's GA as the lab's code runs it: 14 of seeds 0..20 (70 of 0..100; the lab's
    // program, run here under its own random numbers, 17 of 20). The misses tie with the truth
    // on the lab's fitness (e.g. (blue THEN pink) AND (green THEN yellow) before the tops) or
    // never store it.
    let lab = runs(Method::SeedGa, &GaConfig::default(), 20);
    assert!(
        lab.correct >= 12,
        "{} of 20; wrong: {:?}",
        lab.correct,
        lab.wrong
    );
    // The dissertation's text with every chromosome required to fit all good demonstrations:
    // 11 of seeds 0..20 (54 of 0..100).
    let all_good = GaConfig {
        all_good_required: true,
        ..GaConfig::default()
    };
    let ga = runs(Method::ThesisGa, &all_good, 20);
    assert!(
        ga.correct >= 8,
        "{} of 20; wrong: {:?}",
        ga.correct,
        ga.wrong
    );
    assert!(ga.correct < 20);
}

#[test]
fn same_seed_same_tree() {
    let (demos, _) = fig62();
    let cfg = GaConfig::default();
    let run = |seed| match learn(&demos, Method::SeedGa, &cfg, seed, &mut |_| {}) {
        Ok(l) => (l.tree.to_string(), l.fitness),
        Err(e) => panic!("{e}"),
    };
    assert_eq!(run(42), run(42));
    let distinct: std::collections::BTreeSet<String> = (0..8).map(|s| run(s).0).collect();
    assert!(
        distinct.len() > 1,
        "different seeds explore differently: {distinct:?}"
    );
}

#[test]
fn progress_reports_every_generation() {
    let (demos, _) = fig62();
    let cfg = GaConfig {
        generations: 7,
        population: 20,
        ..GaConfig::default()
    };
    let mut steps = Vec::new();
    let learned = learn(&demos, Method::SeedGa, &cfg, 3, &mut |p| {
        steps.push((p.step, p.total))
    });
    assert!(learned.is_ok());
    assert_eq!(steps, (1..=7).map(|s| (s, 7)).collect::<Vec<_>>());
}

#[test]
fn bad_settings_are_refused() {
    let (demos, _) = fig62();
    let cfg = GaConfig {
        population: 1,
        ..GaConfig::default()
    };
    let err = learn(&demos, Method::SeedGa, &cfg, 0, &mut |_| {})
        .err()
        .map(|e| e.to_string());
    assert_eq!(
        err.as_deref(),
        Some("invalid learner setting population = 1: needs at least 2 individuals")
    );
    let cfg = GaConfig {
        crossover_prob: 1.5,
        ..GaConfig::default()
    };
    assert!(learn(&demos, Method::SeedGa, &cfg, 0, &mut |_| {}).is_err());
}
