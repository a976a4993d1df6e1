//! Three `teamtree agent` processes (timed executors) finish one task over DDS, on loopback
//! only (the test re-runs itself in a loopback-only network namespace): every behavior is
//! finished exactly once.

use std::collections::BTreeMap;
use std::process::Command;
use std::time::Instant;

use teamtree_drivers::netns::isolate;

#[test]
fn three_agent_processes_finish_the_task_once_each() {
    if !isolate("three_agent_processes_finish_the_task_once_each") {
        return;
    }
    let tree = "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)AND(PLACE milk)AND(PLACE spoon))THEN(PLACE tray))";
    let names = ["robot1", "robot2", "robot3"];
    let started = Instant::now();
    let children: Vec<_> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            Command::new(env!("CARGO_BIN_EXE_teamtree"))
                .args([
                    "agent",
                    "--name",
                    n,
                    "--tree",
                    tree,
                    "--domain",
                    "43",
                    "--only-network",
                    "127.0.0.1",
                    "--team",
                    &names.join(","),
                ])
                .args([
                    "--durations",
                    "0.5..1.5",
                    "--seed",
                    &(i + 1).to_string(),
                    "--max-time",
                    "90",
                    "--linger",
                    "2",
                ])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("spawn agent")
        })
        .collect();
    let outputs: Vec<_> = children
        .into_iter()
        .map(|c| c.wait_with_output().expect("agent output"))
        .collect();
    let wall = started.elapsed();
    let mut finished: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut started_by: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (n, o) in names.iter().zip(&outputs) {
        let text = String::from_utf8_lossy(&o.stdout);
        println!(
            "--- {n} (exit {:?}) ---\n{text}{}",
            o.status.code(),
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(o.status.success(), "{n} did not finish the task");
        assert!(
            text.lines().any(|l| l.ends_with(&format!("{n} task done"))),
            "{n} never saw the task done"
        );
        for l in text.lines() {
            let mut parts = l.splitn(3, ' ');
            let (_, who, rest) = (
                parts.next(),
                parts.next().unwrap_or(""),
                parts.next().unwrap_or(""),
            );
            if let Some(b) = rest.strip_prefix("finished ") {
                finished
                    .entry(b.to_string())
                    .or_default()
                    .push(who.to_string());
            }
            if let Some(b) = rest.strip_prefix("started ") {
                started_by
                    .entry(b.to_string())
                    .or_default()
                    .push(who.to_string());
            }
        }
    }
    let behaviors = [
        "PLACE cup",
        "PLACE tea",
        "PLACE sugar",
        "PLACE milk",
        "PLACE spoon",
        "PLACE tray",
    ];
    for b in behaviors {
        assert_eq!(
            finished.get(b).map(|v| v.len()),
            Some(1),
            "{b} finished by {:?}",
            finished.get(b)
        );
        assert_eq!(
            started_by.get(b).map(|v| v.len()),
            Some(1),
            "{b} started by {:?}",
            started_by.get(b)
        );
    }
    assert_eq!(finished.len(), behaviors.len());
    println!(
        "FIGURES: wall {:.2} s for 3 processes (incl. 2 s linger); finished by: {finished:?}",
        wall.as_secs_f64()
    );
}
