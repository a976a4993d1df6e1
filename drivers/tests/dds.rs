//! DDS tests: two participants in one process, a late joiner, and three `teamtree agent`
//! processes finishing a task together.
//!
//! Network rule: DDS discovery multicasts on every interface, so each test here first makes sure
//! it runs in a network namespace that has only `lo`. If it is not in one already (under
//! `shared/scripts/netns-run`, say), it re-runs itself inside a fresh one made with
//! `unshare --net` (root, util-linux and iproute2 needed) and passes or fails with that run.
//! Every participant is also restricted to 127.0.0.1 (`only_networks`).
//!
//! Waiting for DDS delivery polls with a generous deadline; no test asserts a duration.

use teamtree_drivers::netns::isolate;

use std::net::{IpAddr, Ipv4Addr};
use std::process::Command;
use std::time::{Duration, Instant};

use teamtree_drivers::types::PeerState;
use teamtree_drivers::{DdsConfig, DdsTransport};
use teamtree_runtime::{AgentId, AgentKind, Claim, Grant, PeerMessage, Seen, Transport};
use teamtree_tree::NodeId;

fn loopback(domain: u16, name: &str) -> DdsConfig {
    DdsConfig {
        domain_id: domain,
        node_name: name.into(),
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
        ..DdsConfig::default()
    }
}

fn msg(from: &str, seq: u64) -> PeerMessage {
    PeerMessage {
        from: AgentId::new(from),
        kind: AgentKind::Robot,
        tree_hash: 0xfeed,
        seq,
        stamp: seq * 1000,
        seen: vec![Seen {
            agent: AgentId::new("b"),
            incarnation: 1,
            seq: 2,
        }],
        claim: Some(Claim {
            node: NodeId(3),
            potential: 0.75,
            seq,
        }),
        working: None,
        done: vec![0b11],
        skills: vec![(NodeId(1), 0)],
        incarnation: 1,
        grants: vec![Grant {
            holder: AgentId::new(from),
            incarnation: 1,
            node: NodeId(3),
            seq,
        }],
        plan: vec![(NodeId(3), 7.5), (NodeId(4), 0.25)],
    }
}

/// Drain `t` until `want` says yes or 20 s pass; returns everything received.
fn drain_until(t: &mut DdsTransport, want: impl Fn(&[PeerMessage]) -> bool) -> Vec<PeerMessage> {
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut got = Vec::new();
    while Instant::now() < deadline {
        got.extend(t.drain().expect("drain"));
        if want(&got) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    got
}

#[test]
fn two_participants_exchange_peer_state() {
    if !isolate("two_participants_exchange_peer_state") {
        return;
    }
    let mut a = DdsTransport::new(&loopback(41, "a")).expect("participant a");
    let mut b = DdsTransport::new(&loopback(41, "b")).expect("participant b");
    // b publishes first so it knows its own name and drops its own samples.
    b.publish(&msg("b", 1)).expect("publish b");
    // Keep publishing (like the heartbeat) until b has seen a's state 5 or later.
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut got = Vec::new();
    let mut seq = 0;
    while Instant::now() < deadline && !got.iter().any(|m: &PeerMessage| m.seq >= 5) {
        seq += 1;
        a.publish(&msg("a", seq)).expect("publish a");
        got.extend(b.drain().expect("drain b"));
        std::thread::sleep(Duration::from_millis(50));
    }
    let last = got
        .iter()
        .filter(|m| m.from.as_str() == "a")
        .max_by_key(|m| m.seq)
        .expect("b heard a");
    assert_eq!(last, &msg("a", last.seq), "the message arrives unchanged");
    assert!(
        got.iter().all(|m| m.from.as_str() == "a"),
        "b does not hear itself: {got:?}"
    );

    // A garbled state on the wire (kind 7) is rejected and counted, not delivered.
    let before = b.stats().rejected;
    let mut bad = PeerState::from(&msg("a", 1000));
    bad.kind = 7;
    a.publish_state(bad).expect("publish bad");
    a.publish(&msg("a", 1001)).expect("publish good");
    let got = drain_until(&mut b, |g| g.iter().any(|m| m.seq == 1001));
    assert!(
        got.iter().any(|m| m.seq == 1001),
        "the good state after the bad one arrives"
    );
    assert!(
        got.iter().all(|m| m.seq != 1000),
        "the bad state is not delivered"
    );
    assert_eq!(b.stats().rejected, before + 1);
}

#[test]
fn late_joiner_gets_the_current_state() {
    if !isolate("late_joiner_gets_the_current_state") {
        return;
    }
    let mut a = DdsTransport::new(&loopback(42, "a")).expect("participant a");
    for seq in 1..=3 {
        a.publish(&msg("a", seq)).expect("publish");
    }
    // b joins after a published and a publishes nothing more: transient-local delivers.
    let mut b = DdsTransport::new(&loopback(42, "b")).expect("participant b");
    let got = drain_until(&mut b, |g| g.iter().any(|m| m.seq == 3));
    assert!(
        got.iter().any(|m| m.seq == 3),
        "late joiner did not get a's latest state: {got:?}"
    );
}

#[test]
fn peer_latency_bench_measures_every_sample_between_two_processes() {
    if !isolate("peer_latency_bench_measures_every_sample_between_two_processes") {
        return;
    }
    let out = Command::new(env!("CARGO_BIN_EXE_teamtree-drivers-peer-latency"))
        .args(["--count", "100", "--rate", "50", "--warmup", "1"])
        .args(["--domain", "44", "--only-network", "127.0.0.1", "--json"])
        .output()
        .expect("run the benchmark");
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "benchmark failed");
    let report: teamtree_drivers::latency::LatencyReport =
        serde_json::from_str(text.lines().last().expect("a figures line")).expect("JSON figures");
    assert_eq!(report.expected, 100);
    assert_eq!(
        report.received, 100,
        "a reliable topic at 50 Hz loses nothing"
    );
    assert_eq!(report.duplicates, 0);
    assert!(
        report.min_us > 0.0
            && report.min_us <= report.median_us
            && report.median_us <= report.p99_us
            && report.p99_us <= report.max_us,
        "{report:?}"
    );
}
