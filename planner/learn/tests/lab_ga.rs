//! `--method seed-ga` scores every gene as the lab's own code does: the genes and scores in
//! tests/data/lab_ga_scores.txt were computed by the lab's `task_ops.taskFitness` (see
//! scripts/lab-ga-oracle.py), on Fig. 6.2 and on eight objects with partial bad
//! demonstrations, over rules up to many generations deep.

use teamtree_learn::chromosome::Chromosome;
use teamtree_learn::seed_ga::RuleBook;
use teamtree_learn::{Demos, GaConfig};
use teamtree_tree::Goal;

struct Set {
    name: String,
    objects: usize,
    good: Vec<Vec<String>>,
    bad: Vec<Vec<String>>,
    genes: Vec<(u32, Goal, u32, f64, i64, usize)>,
}

fn field<T: std::str::FromStr>(words: &[&str], i: usize, line: usize) -> T {
    match words.get(i).and_then(|w| w.parse().ok()) {
        Some(v) => v,
        None => panic!("lab_ga_scores.txt line {line}: field {i} of {words:?}"),
    }
}

fn sets() -> Vec<Set> {
    let text = include_str!("data/lab_ga_scores.txt");
    let mut sets: Vec<Set> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let names = || words[1..].iter().map(|w| format!("o{w}")).collect();
        match (words.first().copied(), sets.last_mut()) {
            (None | Some("#"), _) => {}
            (Some("demos"), _) => sets.push(Set {
                name: words[1].to_string(),
                objects: field(&words, 2, i + 1),
                good: vec![],
                bad: vec![],
                genes: vec![],
            }),
            (Some("good"), Some(s)) => s.good.push(names()),
            (Some("bad"), Some(s)) => s.bad.push(names()),
            (Some("gene"), Some(s)) => {
                let op = match words[2] {
                    "T" => Goal::Then,
                    "A" => Goal::And,
                    "O" => Goal::Or,
                    other => panic!("line {}: constraint {other}", i + 1),
                };
                s.genes.push((
                    field(&words, 1, i + 1),
                    op,
                    field(&words, 3, i + 1),
                    field(&words, 4, i + 1),
                    field(&words, 5, i + 1),
                    i + 1,
                ));
            }
            _ => panic!("line {}: {line}", i + 1),
        }
    }
    sets
}

#[test]
fn every_gene_scores_and_is_stored_as_in_the_labs_code() {
    let sets = sets();
    assert_eq!(sets.len(), 2);
    for set in sets {
        let demos = match Demos::from_names(&set.good, &set.bad, &set.name) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(demos.objects(), set.objects);
        // The lab numbers objects by name; the learner by first appearance.
        let id = |n: u32| -> u32 {
            if n as usize >= set.objects {
                return n;
            }
            match demos.alphabet.id(&format!("o{n}")) {
                Some(i) => u32::from(i),
                None => panic!("{}: object o{n}", set.name),
            }
        };
        let mut book = RuleBook::new(&demos, &GaConfig::default());
        let mut stored = std::collections::BTreeSet::new();
        for &(left, constraint, right, score, stored_as, line) in &set.genes {
            let c = Chromosome {
                left: id(left),
                constraint,
                right: id(right),
            };
            let ours = match book.fitness(c) {
                Ok(s) => s,
                Err(e) => panic!("line {line}: {e}"),
            };
            assert_eq!(ours, score, "line {line}: score of {c:?}");
            let expected = u32::try_from(stored_as).ok();
            assert_eq!(book.rule_of(c), expected, "line {line}: stored as");
            stored.extend(expected);
        }
        assert!(
            stored.len() > 30,
            "{}: only {} rules stored",
            set.name,
            stored.len()
        );
        assert_eq!(book.len(), set.objects + stored.len());
    }
}

fn fig6_2() -> Demos {
    match Demos::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/fig6_2_demos.yaml"
    ))) {
        Ok(d) => d,
        Err(e) => panic!("{e}"),
    }
}

fn demos(good: &[&[&str]], bad: &[&[&str]]) -> Demos {
    let v = |d: &[&[&str]]| -> Vec<Vec<String>> {
        d.iter()
            .map(|s| s.iter().map(|x| x.to_string()).collect())
            .collect()
    };
    match Demos::from_names(&v(good), &v(bad), "test") {
        Ok(d) => d,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn with_as_many_bad_demonstrations_as_good_the_lab_ga_cannot_store_the_truth() {
    // Fig. 6.2 and a third bad demonstration: the truth fits 3 good and rejects 3 bad, so the
    // lab's fitness gives it (3 - 3) * 72 = 0 and it is never stored; inference still learns it.
    let mut d = fig6_2();
    let third = d
        .alphabet
        .ids(&[
            "orange_top",
            "blue_leg",
            "green_leg",
            "yellow_bar",
            "pink_bar",
        ])
        .unwrap_or_default();
    d.bad.push(third);
    let truth = match teamtree_tree::parse("((((PLACE green_leg)AND(PLACE blue_leg))THEN((PLACE yellow_bar)AND(PLACE pink_bar)))THEN((PLACE orange_top)OR(PLACE purple_top)))") {
        Ok(t) => t,
        Err(e) => panic!("{e}"),
    };
    let cfg = GaConfig::default();
    let report = |m| match teamtree_learn::compare_runs(&d, &truth, m, &cfg, 0, 4, &mut |_, _| {}) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(report(teamtree_learn::Method::SeedGa).correct, 0);
    assert_eq!(report(teamtree_learn::Method::Infer).correct, 4);
}

#[test]
fn more_bad_demonstrations_than_good_leave_the_lab_ga_with_nothing() {
    let d = demos(&[&["a", "b"]], &[&["b", "a"], &["a"], &["b"]]);
    let err = teamtree_learn::learn(
        &d,
        teamtree_learn::Method::SeedGa,
        &GaConfig {
            population: 50,
            generations: 3,
            ..GaConfig::default()
        },
        0,
        &mut |_| {},
    )
    .err()
    .map(|e| e.to_string());
    assert!(
        err.as_deref()
            .is_some_and(|e| e.starts_with("seed-ga learned nothing")),
        "{err:?}"
    );
}

/// The lab's way of writing a tree: `(THEN(AND(PLACE a)(PLACE b))(PLACE c))`.
fn lab_notation(e: &teamtree_learn::Expr, demos: &Demos) -> String {
    match e {
        teamtree_learn::Expr::Leaf(o) => format!("(PLACE {})", demos.alphabet.name(*o)),
        teamtree_learn::Expr::Op(g, cs) => {
            let parts: String = cs.iter().map(|c| lab_notation(c, demos)).collect();
            format!("({g}{parts})")
        }
    }
}

/// Replay whole runs of the lab's program made under teamtree's Rng (scripts/lab-ga-oracle.py
/// `runs`): each seed must store as many rules and end with the same tree. The number of runs
/// checked, and how many learned the truth (lines that say).
fn replay_runs(data: &str) -> (usize, usize) {
    let demos = fig6_2();
    let (mut checked, mut correct) = (0, 0);
    for line in data.lines() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let words: Vec<&str> = line.splitn(5, ' ').collect();
        let (seed, population, generations, rules): (u64, usize, usize, usize) = (
            field(&words, 0, checked + 1),
            field(&words, 1, checked + 1),
            field(&words, 2, checked + 1),
            field(&words, 3, checked + 1),
        );
        // The tree, then (in runs FIRST LAST output) whether it is the truth's language.
        let (tree, truth) = match words.get(4).and_then(|w| w.rsplit_once(' ')) {
            Some((t, ok @ ("True" | "False"))) => (t, Some(ok == "True")),
            _ => (words.get(4).copied().unwrap_or(""), None),
        };
        let config = GaConfig {
            population,
            generations,
            ..GaConfig::default()
        };
        let run = match teamtree_learn::seed_ga::run(&demos, &config, seed, &mut |_| {}) {
            Ok(r) => r,
            Err(e) => panic!("seed {seed}: {e}"),
        };
        assert_eq!(run.rules, rules, "seed {seed}: rules stored");
        assert_eq!(lab_notation(&run.tree, &demos), tree, "seed {seed}: tree");
        correct += usize::from(truth == Some(true));
        checked += 1;
    }
    (checked, correct)
}

#[test]
fn whole_runs_store_the_same_rules_and_end_with_the_same_tree_as_the_labs_program() {
    // tests/data/lab_ga_runs.txt: the lab's hierarchicalGA.main_algo on Fig. 6.2, its random
    // draws taken from teamtree's Rng under each seed (scripts/lab-ga-oracle.py runs).
    assert_eq!(replay_runs(include_str!("data/lab_ga_runs.txt")).0, 10);
    // tests/data/lab_ga_runs_1000.txt: 34 seeds at the lab's defaults (runs 0 100).
    assert_eq!(
        replay_runs(include_str!("data/lab_ga_runs_1000.txt")),
        (34, 25)
    );
}

/// Run `seed-ga --lab-random` on each seed of a `rates` file of the unmodified program
/// (scripts/lab-ga-oracle.py `rates`): each must end with the program's tree. The seeds
/// checked and how many learned the truth.
fn replay_rates(data: &str) -> (usize, usize) {
    let demos = fig6_2();
    let config = GaConfig {
        lab_random: true,
        ..GaConfig::default()
    };
    let (mut checked, mut correct) = (0, 0);
    for line in data.lines() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let words: Vec<&str> = line.splitn(3, ' ').collect();
        let seed: u64 = field(&words, 0, checked + 1);
        let learned = match teamtree_learn::learn(
            &demos,
            teamtree_learn::Method::SeedGa,
            &config,
            seed,
            &mut |_| {},
        ) {
            Ok(l) => l,
            Err(e) => panic!("seed {seed}: {e}"),
        };
        assert_eq!(
            lab_notation(&learned.expr, &demos),
            words[2],
            "seed {seed}: tree"
        );
        correct += usize::from(words[1] == "True");
        checked += 1;
    }
    (checked, correct)
}

#[test]
fn under_the_labs_own_random_numbers_each_seed_ends_with_the_labs_own_tree() {
    // tests/data/lab_ga_rates_*.txt: the unmodified program under np.random.seed(s) and
    // random.seed(s). `--lab-random` draws from the same two Mersenne Twisters.
    assert_eq!(
        replay_rates(include_str!("data/lab_ga_rates_0_40.txt")),
        (40, 34)
    );
    assert_eq!(
        replay_rates(include_str!("data/lab_ga_rates_40_100.txt")),
        (60, 48)
    );
}

#[test]
fn the_labs_generators_take_seeds_below_2_to_the_32() {
    let config = GaConfig {
        lab_random: true,
        ..GaConfig::default()
    };
    let err = teamtree_learn::learn(
        &fig6_2(),
        teamtree_learn::Method::SeedGa,
        &config,
        1 << 32,
        &mut |_| {},
    )
    .err()
    .map(|e| e.to_string());
    assert!(
        err.as_deref().is_some_and(|e| e.contains("below 2^32")),
        "{err:?}"
    );
}
