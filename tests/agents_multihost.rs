//! Several hosts: three `teamtree agent` processes, each in its own network namespace ("host"),
//! joined by veth pairs to a bridge in a fourth ("switch"), finish one task over DDS with
//! discovery by multicast across the veths. Every host loses 10 % of the packets it sends; in
//! the middle of the task one host's link is cut (`ip link set … down` on the switch side) and
//! healed. Asserted: every agent completes; every behavior done exactly once; THEN order kept;
//! no two agents on one behavior at once.
//!
//! Loss: `tc qdisc add dev eth0 root netem loss 10%` is tried first. Kernels without sch_netem
//! (this one: "Error: Specified qdisc kind is unknown.") get the same loss from nftables
//! instead: `numgen random mod 100 < 10 drop` on the host's output to eth0 (package nftables).
//! The test prints which one it used, and with nftables the packets dropped and passed.
//!
//! The cut lasts twice the lease (8 s): the cut host is a minority (one of three votes), so it
//! starts nothing once cut off and stops the behavior it was on within the lease (it fences),
//! while the two others, a majority, expire it and go on, taking over its behavior. Asserted
//! besides: nothing is done twice, and the majority started work during the cut.
//!
//! Isolation: the test re-runs itself under `unshare --net --mount` (root); the namespaces are
//! made with `ip netns add` on a private tmpfs over /run/netns inside that mount namespace, so
//! nothing outside the test's own namespaces is touched, and they vanish with the process.

mod agents;

use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

use agents::{parse, Spec, Team};
use teamtree_tree::FlatTree;

const TREE: &str =
    "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)AND(PLACE milk)AND(PLACE spoon))THEN(PLACE tray))";
const HOSTS: usize = 3;
const LOSS_PERCENT: u32 = 10;
/// How long the link stays cut; `TEAMTREE_CUT_MS` overrides it (to try a cut longer than the
/// lease by hand: the assertions then say what went wrong).
fn cut() -> Duration {
    let ms = std::env::var("TEAMTREE_CUT_MS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(8000);
    Duration::from_millis(ms)
}

/// Run `cmd` with `sh -c`; its stdout, or the command and its stderr.
fn sh(cmd: &str) -> Result<String, String> {
    let out = Command::new("sh")
        .args(["-c", cmd])
        .output()
        .map_err(|e| format!("{cmd}: {e}"))?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        Err(format!(
            "`{cmd}` failed ({:?}): {}",
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

fn must(cmd: &str) -> String {
    sh(cmd).unwrap_or_else(|e| panic!("{e}"))
}

/// `true`: in the private namespaces, run the body. `false`: it ran (and passed) in a child.
fn in_private_namespaces(test: &str) -> bool {
    if std::env::var_os("TEAMTREE_HOSTS_CHILD").is_some() {
        return true;
    }
    let exe = std::env::current_exe().expect("test binary path");
    let out = Command::new("unshare")
        .args(["--net", "--mount", "--propagation", "private", "--"])
        .arg(&exe)
        .args([test, "--exact", "--nocapture", "--test-threads=1"])
        .env("TEAMTREE_HOSTS_CHILD", "1")
        .output()
        .expect("cannot run unshare (util-linux)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("--- {test} in private namespaces ---\n{stdout}");
    eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        out.status.success(),
        "{test} failed inside the namespaces (needs root for `unshare --net --mount`)"
    );
    assert!(stdout.contains("1 passed"), "{test} did not run inside");
    false
}

fn addr(i: usize) -> String {
    format!("10.77.0.{}", i + 1)
}

/// A switch namespace with a bridge (multicast snooping off, so discovery floods), and one
/// namespace per host with `eth0` (a veth to the bridge), an address and a multicast route.
fn build_hosts() {
    must("mkdir -p /run/netns && mount -t tmpfs tt-netns /run/netns");
    must("ip link set lo up");
    must("ip netns add sw");
    must("ip -n sw link set lo up");
    must("ip -n sw link add br0 type bridge mcast_snooping 0");
    must("ip -n sw link set br0 up");
    for i in 0..HOSTS {
        let h = format!("h{}", i + 1);
        must(&format!("ip netns add {h}"));
        must(&format!(
            "ip -n sw link add v{h} type veth peer name eth0 netns {h}"
        ));
        must(&format!("ip -n sw link set v{h} master br0"));
        must(&format!("ip -n sw link set v{h} up"));
        must(&format!("ip -n {h} link set lo up"));
        must(&format!("ip -n {h} addr add {}/24 dev eth0", addr(i)));
        must(&format!("ip -n {h} link set eth0 multicast on up"));
        must(&format!("ip -n {h} route add 224.0.0.0/4 dev eth0"));
    }
}

#[derive(Debug, PartialEq)]
enum Loss {
    Netem,
    /// netem failed with this error; nftables drops instead.
    Nft {
        netem_error: String,
    },
}

fn add_loss() -> Loss {
    let netem: Vec<Result<String, String>> = (0..HOSTS)
        .map(|i| {
            sh(&format!(
                "ip netns exec h{} tc qdisc add dev eth0 root netem loss {LOSS_PERCENT}%",
                i + 1
            ))
        })
        .collect();
    if netem.iter().all(Result::is_ok) {
        return Loss::Netem;
    }
    let netem_error = netem.into_iter().find_map(Result::err).unwrap_or_default();
    for i in 0..HOSTS {
        must(&format!(
            "ip netns exec h{} nft -f - <<'EOF'\n\
             table inet teamtree_loss {{\n\
               chain out {{\n\
                 type filter hook output priority 0; policy accept;\n\
                 oifname \"eth0\" numgen random mod 100 < {LOSS_PERCENT} counter drop\n\
                 oifname \"eth0\" counter accept\n\
               }}\n\
             }}\nEOF",
            i + 1
        ));
    }
    Loss::Nft { netem_error }
}

/// (dropped, passed) packets on every host's eth0 output, from the nftables counters.
fn nft_counters() -> (u64, u64) {
    let (mut dropped, mut passed) = (0, 0);
    for i in 0..HOSTS {
        let text = must(&format!(
            "ip netns exec h{} nft list table inet teamtree_loss",
            i + 1
        ));
        for l in text.lines() {
            let packets = l
                .split_once("counter packets ")
                .and_then(|(_, r)| r.split_whitespace().next())
                .and_then(|n| n.parse::<u64>().ok());
            match packets {
                Some(n) if l.trim_end().ends_with("drop") => dropped += n,
                Some(n) if l.trim_end().ends_with("accept") => passed += n,
                _ => {}
            }
        }
    }
    (dropped, passed)
}

#[test]
fn agents_on_three_hosts_finish_the_task_through_loss_and_a_cut_link() {
    if !in_private_namespaces("agents_on_three_hosts_finish_the_task_through_loss_and_a_cut_link") {
        return;
    }
    build_hosts();
    let loss = add_loss();
    println!("loss: {loss:?}");
    let tree = Arc::new(FlatTree::new(
        &teamtree_tree::load(TREE, "<test>").expect("tree"),
    ));
    let names: Vec<String> = (1..=HOSTS).map(|i| format!("robot{i}")).collect();
    let specs: Vec<Spec> = names
        .iter()
        .enumerate()
        .map(|(i, n)| Spec {
            name: n.clone(),
            prefix: ["ip", "netns", "exec", &format!("h{}", i + 1)]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            args: [
                "--tree",
                TREE,
                "--domain",
                "52",
                "--only-network",
                &addr(i),
                "--team",
                &names.join(","),
                "--durations",
                "1.5..2.5",
                "--seed",
                &(i + 1).to_string(),
                "--max-time",
                "120",
                "--linger",
                "3",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        })
        .collect();
    let mut team = Team::start(&specs);
    // Cut the link of the first host to start a behavior of the AND step, while it works.
    let first_and = team.wait_for(Duration::from_secs(60), |l| {
        parse(&l.text, &names[l.agent])
            .and_then(|(_, rest)| rest.strip_prefix("started "))
            .is_some_and(|b| b != "PLACE cup")
    });
    let Some(first_and) = first_and else {
        team.finish(Duration::from_secs(1));
        team.dump();
        panic!("nobody started the AND step");
    };
    let cut_host = first_and.agent + 1;
    must(&format!("ip -n sw link set vh{cut_host} down"));
    let cut_at = Instant::now();
    // Keep reading while the link is down, then heal it.
    let _ = team.wait_for(cut(), |_| false);
    must(&format!("ip -n sw link set vh{cut_host} up"));
    let cut_for = cut_at.elapsed();
    let healed_at = cut_at + cut_for;
    let codes = team.finish(Duration::from_secs(120));
    team.dump();
    // The cut host holds one of three votes: once cut off it starts nothing (a start granted
    // just before the cut has 0.5 s to show) and it stops its behavior within the lease.
    let cut_index = cut_host - 1;
    let during = |l: &&agents::Line| l.at > cut_at + Duration::from_millis(500) && l.at < healed_at;
    let minority_started: Vec<&str> = team
        .lines
        .iter()
        .filter(|l| l.agent == cut_index)
        .filter(during)
        .filter(|l| l.text.contains(" started "))
        .map(|l| l.text.as_str())
        .collect();
    assert!(
        minority_started.is_empty(),
        "h{cut_host} started while cut off: {minority_started:?}"
    );
    let lease = Duration::from_secs(4);
    let stopped = team.lines.iter().find(|l| {
        l.agent == cut_index
            && (l.text.contains(" fenced") || l.text.contains(" finished "))
            && l.at > cut_at
    });
    assert!(
        stopped.is_some_and(|l| l.at < cut_at + lease + Duration::from_millis(500)),
        "h{cut_host} neither fenced nor finished within the lease of the cut: {stopped:?}"
    );
    let majority_started = team
        .lines
        .iter()
        .filter(|l| l.agent != cut_index)
        .filter(during)
        .filter(|l| l.text.contains(" started "))
        .count();
    assert!(
        majority_started > 0,
        "the majority started nothing during a cut of {:.1} s",
        cut().as_secs_f64()
    );
    for (i, n) in names.iter().enumerate() {
        assert_eq!(codes[i], Some(0), "{n} did not finish the task");
        assert!(
            team.lines_of(i)
                .any(|l| l.ends_with(&format!("{n} task done"))),
            "{n} never saw the task done"
        );
    }
    let finished = agents::finished_counts(&team);
    assert_eq!(
        finished.len(),
        tree.behaviors.len(),
        "finished: {finished:?}"
    );
    assert!(
        finished.values().all(|by| by.len() == 1),
        "a behavior finished twice: {finished:?}"
    );
    let violations = agents::violations(&team, &tree, true);
    assert!(violations.is_empty(), "violations: {violations:#?}");
    let done_at = team
        .lines
        .iter()
        .filter(|l| l.text.ends_with("task done"))
        .map(|l| l.at)
        .max()
        .expect("task done lines");
    let loss_figure = match &loss {
        Loss::Netem => format!("netem loss {LOSS_PERCENT}%"),
        Loss::Nft { netem_error } => {
            let (dropped, passed) = nft_counters();
            assert!(dropped > 0, "the loss rule dropped nothing");
            format!(
                "nftables loss {LOSS_PERCENT}% (netem: {netem_error}): dropped {dropped} of {} packets ({:.1} %)",
                dropped + passed,
                100.0 * dropped as f64 / (dropped + passed).max(1) as f64
            )
        }
    };
    println!(
        "FIGURES: {loss_figure}; link of h{cut_host} ({}) cut for {:.2} s while on {}; task done {:.2} s after the heal; finished by {finished:?}",
        names[cut_host - 1],
        cut_for.as_secs_f64(),
        parse(&first_and.text, &names[first_and.agent])
            .and_then(|(_, r)| r.strip_prefix("started "))
            .unwrap_or(""),
        done_at.duration_since(healed_at).as_secs_f64()
    );
}
