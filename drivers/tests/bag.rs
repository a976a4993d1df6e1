//! MCAP bags: round trip, ROS 2 schemas, standard readers (Python `mcap` +
//! `mcap-ros2-support`), recovery of truncated, corrupted and SIGKILLed recordings, malformed
//! payloads counted, fuzzed readers, and record/play over DDS (inside a loopback-only network
//! namespace, as in tests/dds.rs).

use teamtree_drivers::netns::isolate;

use std::io::{BufRead, BufReader};
use std::net::{IpAddr, Ipv4Addr};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use proptest::prelude::*;
use teamtree_drivers::bag::dds::{play, DdsLink, PlayOptions, Recorder, TopicSpec};
use teamtree_drivers::bag::{
    bag_info, read_bag, registry_from_schema, scan_bytes, BagOptions, BagWriter, MAGIC,
    PEER_STATE_TOPIC,
};
use teamtree_drivers::cdr;
use teamtree_drivers::types::{Header, JointState, RosMessage, Time};
use teamtree_runtime::{AgentId, AgentKind, PeerMessage, Seen};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("teamtree-bag-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

fn joint_state(i: u64) -> JointState {
    JointState {
        header: Header {
            stamp: Time::from_nanos(i * 10_000_000),
            frame_id: "base".into(),
        },
        name: vec!["left_s0".into(), "left_s1".into()],
        position: vec![i as f64 * 0.01, -0.5],
        velocity: vec![0.1, 0.2],
        effort: vec![],
    }
}

fn peer(i: u64) -> PeerMessage {
    PeerMessage {
        from: AgentId::new("robot1"),
        kind: AgentKind::Robot,
        tree_hash: 0xfeed,
        seq: i,
        stamp: i * 1_000_000,
        seen: vec![Seen {
            agent: AgentId::new("human1"),
            incarnation: 1,
            seq: i / 2,
        }],
        claim: None,
        working: None,
        done: vec![i],
        skills: vec![],
        incarnation: 1,
        grants: vec![],
        plan: Vec::new(),
    }
}

/// 100 joint states and 10 peer states, one writer; returns the payloads in order.
fn write_sample_bag(path: &Path, options: BagOptions) -> Vec<(String, Vec<u8>)> {
    let mut w = BagWriter::create(path, options).expect("create bag");
    let mut sent = Vec::new();
    for i in 0..100u64 {
        let js = joint_state(i);
        w.write("/robot/joint_states", i * 10_000_000, &js)
            .expect("write joint state");
        sent.push((
            "/robot/joint_states".to_string(),
            js.to_payload(w.registry()).expect("encode"),
        ));
        if i % 10 == 0 {
            let p = peer(i);
            w.write_peer(i * 10_000_000, &p).expect("write peer");
            let ps = teamtree_drivers::types::PeerState::from(&p);
            sent.push((
                PEER_STATE_TOPIC.to_string(),
                ps.to_payload(w.registry()).expect("encode"),
            ));
        }
    }
    w.finish().expect("finish");
    sent
}

#[test]
fn round_trip_keeps_payloads_schemas_and_order() {
    let path = tmp("roundtrip.mcap");
    let sent = write_sample_bag(&path, BagOptions::default());
    let (scan, msgs) = read_bag(&path).expect("read");
    assert!(scan.complete, "{:?}", scan.problems);
    assert!(scan.problems.is_empty(), "{:?}", scan.problems);
    assert_eq!(scan.profile.as_deref(), Some("ros2"));
    assert_eq!(msgs.len(), 110);
    let got: Vec<(String, Vec<u8>)> = msgs
        .iter()
        .map(|m| (scan.channels[&m.channel_id].topic.clone(), m.data.clone()))
        .collect();
    assert_eq!(got, sent);
    for m in &msgs {
        assert_eq!(&m.data[..4], &[0, 1, 0, 0]);
    }
    let js_ch = scan
        .channels
        .values()
        .find(|c| c.topic == "/robot/joint_states")
        .expect("channel");
    assert_eq!(js_ch.message_encoding, "cdr");
    let schema = scan.schema_of(js_ch.id).expect("schema");
    assert_eq!(schema.name, "sensor_msgs/JointState");
    assert_eq!(schema.encoding, "ros2msg");
    let text = String::from_utf8(schema.data.clone()).expect("utf8");
    assert!(text.contains(&format!("{}\nMSG: std_msgs/Header\n", "=".repeat(80))));
    assert!(text.contains("MSG: builtin_interfaces/Time"));
    // The schema in the bag is enough to decode the payload again.
    let reg = registry_from_schema(&schema.name, &text).expect("schema parses");
    cdr::decode_payload(&reg, "sensor_msgs/JointState", &msgs[0].data).expect("decode");
    assert_eq!(
        JointState::from_payload(&reg, &msgs[0].data).expect("convert"),
        joint_state(0)
    );
    let seqs: Vec<u32> = msgs
        .iter()
        .filter(|m| m.channel_id == js_ch.id)
        .map(|m| m.sequence)
        .collect();
    assert_eq!(seqs, (0..100).collect::<Vec<u32>>());

    let info = bag_info(&path).expect("info");
    assert_eq!(info.messages, 110);
    assert_eq!(info.malformed, 0);
    assert_eq!(info.start, Some(0));
    assert_eq!(info.end, Some(990_000_000));
    let counts: Vec<(String, u64)> = info
        .channels
        .values()
        .map(|c| (c.topic.clone(), c.messages))
        .collect();
    assert_eq!(
        counts,
        [
            ("/robot/joint_states".to_string(), 100),
            (PEER_STATE_TOPIC.to_string(), 10)
        ]
    );
}

/// Bags written by another tool (the Python `mcap` writer, as `ros2 bag record` and Foxglove
/// write them) with zstd- and lz4-compressed chunks: every message is read, none malformed.
#[test]
fn compressed_bags_from_the_python_writer_are_read() {
    let script = r#"
import sys
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer
for name, kind in (("zstd", CompressionType.ZSTD), ("lz4", CompressionType.LZ4)):
    with open(sys.argv[1] + "." + name + ".mcap", "wb") as f:
        w = Writer(f, compression=kind, chunk_size=4096)
        schema = w.register_msgdef("std_msgs/String", "string data")
        for i in range(500):
            w.write_message(topic="/chatter", schema=schema, message={"data": "hello %d" % i},
                            log_time=i * 1000000, publish_time=i * 1000000, sequence=i)
        w.finish()
print("ok")
"#;
    let base = tmp("python_compressed");
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&base)
        .output()
        .expect("python3 must be installed for this test");
    assert!(
        out.status.success(),
        "the python writer failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    for kind in ["zstd", "lz4"] {
        let path = std::path::PathBuf::from(format!("{}.{kind}.mcap", base.display()));
        let (scan, messages) = read_bag(&path).expect("read");
        assert!(scan.problems.is_empty(), "{kind}: {:?}", scan.problems);
        assert_eq!(scan.chunks_skipped, 0, "{kind}");
        assert!(scan.chunks > 1, "{kind}: several chunks");
        assert_eq!(messages.len(), 500, "{kind}");
        let last = &messages[499];
        assert_eq!(last.log_time, 499_000_000);
        assert!(
            String::from_utf8_lossy(&last.data).contains("hello 499"),
            "{kind}: the payload decompressed"
        );
        let info = bag_info(&path).expect("info");
        assert_eq!((info.messages, info.malformed), (500, 0), "{kind}");
    }
}

#[test]
fn standard_python_readers_decode_the_bag() {
    let path = tmp("python.mcap");
    write_sample_bag(&path, BagOptions::default());
    let script = r#"
import sys
try:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
except ImportError as e:
    print("MISSING python packages mcap and mcap-ros2-support (pip install mcap mcap-ros2-support):", e)
    sys.exit(3)
with open(sys.argv[1], "rb") as f:
    r = make_reader(f, decoder_factories=[DecoderFactory()])
    print("profile", r.get_header().profile)
    n = 0
    for schema, channel, message, ros in r.iter_decoded_messages():
        if channel.topic == "/robot/joint_states":
            n += 1
            last = ros
        else:
            print("peer", ros.seq)
    print("joint_states", n, list(last.name), "%.2f" % last.position[0], last.header.stamp.sec, last.header.stamp.nanosec)
    s = r.get_summary()
    print("channels", len(s.channels), "stats", s.statistics.message_count)
"#;
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&path)
        .output()
        .expect("python3 must be installed for this test");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "python mcap reader failed (exit {:?}):\n{stdout}\n{stderr}",
        out.status.code()
    );
    assert!(stdout.contains("profile ros2"), "{stdout}");
    assert!(
        stdout.contains("joint_states 100 ['left_s0', 'left_s1'] 0.99 0 990000000"),
        "{stdout}"
    );
    assert_eq!(stdout.matches("peer ").count(), 10, "{stdout}");
    assert!(stdout.contains("peer 90\n"), "{stdout}");
    assert!(stdout.contains("channels 2 stats 110"), "{stdout}");
}

#[test]
fn truncated_files_give_every_complete_chunk() {
    let path = tmp("full.mcap");
    // Tiny chunks: every few messages close a chunk.
    let sent = write_sample_bag(
        &path,
        BagOptions {
            chunk_size: 512,
            ..BagOptions::default()
        },
    );
    let bytes = std::fs::read(&path).expect("read");
    let mut last = 0;
    let mut saw_partial = false;
    for cut in (MAGIC.len()..bytes.len()).step_by(97) {
        let mut got = Vec::new();
        let scan = scan_bytes(&bytes[..cut], |ch, m| {
            got.push((ch.topic.clone(), m.data.clone()))
        })
        .expect("magic is intact");
        if scan.complete {
            assert_eq!(got.len(), sent.len(), "cut at {cut} after the data end");
        }
        // What is read is exactly a prefix of what was written, and grows with the cut.
        assert_eq!(&sent[..got.len()], &got[..], "cut at {cut}");
        assert!(got.len() >= last, "cut at {cut}");
        last = got.len();
        if !got.is_empty() && got.len() < sent.len() {
            saw_partial = true;
            assert!(!scan.problems.is_empty(), "cut at {cut} reported nothing");
        }
    }
    assert!(saw_partial);
    assert!(last >= 100, "the last cut before the summary kept {last}");
}

#[test]
fn a_corrupt_chunk_is_skipped_and_counted() {
    let path = tmp("corrupt.mcap");
    let sent = write_sample_bag(
        &path,
        BagOptions {
            chunk_size: 1024,
            ..BagOptions::default()
        },
    );
    let mut bytes = std::fs::read(&path).expect("read");
    // Flip a byte in the middle of the data section (inside some chunk's records).
    let at = bytes.len() / 3;
    bytes[at] ^= 0xFF;
    let mut got = Vec::new();
    let scan =
        scan_bytes(&bytes, |ch, m| got.push((ch.topic.clone(), m.data.clone()))).expect("scan");
    assert_eq!(scan.chunks_skipped, 1, "{:?}", scan.problems);
    assert!(scan.complete);
    assert!(
        scan.problems[0].to_string().contains("CRC"),
        "{:?}",
        scan.problems
    );
    assert!(got.len() < sent.len() && got.len() > sent.len() / 2);
    // Every message read is one that was written, in order.
    let mut it = sent.iter();
    for g in &got {
        assert!(it.any(|s| s == g), "unexpected message");
    }
}

#[test]
fn malformed_payloads_are_counted_not_fatal() {
    let path = tmp("malformed.mcap");
    let mut w = BagWriter::create(&path, BagOptions::default()).expect("create");
    w.add_topic("/js", "sensor_msgs/JointState").expect("topic");
    let good = joint_state(1).to_payload(w.registry()).expect("encode");
    w.write_raw("/js", 1, 1, &good).expect("good");
    w.write_raw("/js", 2, 2, &good[..good.len() - 9])
        .expect("truncated");
    w.write_raw("/js", 3, 3, &good).expect("good");
    assert!(
        w.write_raw("/js", 4, 4, &[0x01, 0x00]).is_err(),
        "a payload without encapsulation header is refused"
    );
    assert!(w.add_topic("/js", "std_msgs/String").is_err());
    assert!(w.add_topic("/x", "no_such/Type").is_err());
    w.finish().expect("finish");
    let info = bag_info(&path).expect("info");
    assert_eq!(info.messages, 3);
    assert_eq!(info.malformed, 1);
    assert!(
        info.problems
            .iter()
            .any(|p| p.contains("/js seq 1") && p.contains("truncated")),
        "{:?}",
        info.problems
    );
}

/// The child half of `sigkill_leaves_a_readable_file`.
fn recorder_child(path: &Path) {
    let mut w = BagWriter::create(
        path,
        BagOptions {
            flush_interval: Duration::from_secs(3600),
            ..BagOptions::default()
        },
    )
    .expect("child: create");
    let mut i = 0u64;
    loop {
        for _ in 0..50 {
            w.write("/robot/joint_states", i, &joint_state(i))
                .expect("child: write");
            i += 1;
        }
        w.flush().expect("child: flush");
        println!("flushed {i}");
        // Keep writing unflushed data too: it may or may not survive, but must not break
        // what was flushed.
        for _ in 0..7 {
            w.write("/robot/joint_states", i, &joint_state(i))
                .expect("child: write");
            i += 1;
        }
    }
}

#[test]
fn sigkill_leaves_a_readable_file() {
    if let Some(p) = std::env::var_os("TEAMTREE_BAG_CHILD") {
        recorder_child(Path::new(&p));
        return;
    }
    let path = tmp("killed.mcap");
    let exe = std::env::current_exe().expect("test binary");
    let mut child = Command::new(exe)
        .args(["sigkill_leaves_a_readable_file", "--exact", "--nocapture"])
        .env("TEAMTREE_BAG_CHILD", &path)
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn recorder child");
    let stdout = child.stdout.take().expect("child stdout");
    let mut flushed = 0u64;
    for line in BufReader::new(stdout).lines() {
        let line = line.expect("child output");
        if let Some(n) = line.strip_prefix("flushed ") {
            flushed = n.trim().parse().expect("count");
            if flushed >= 500 {
                break;
            }
        }
    }
    child.kill().expect("SIGKILL the recorder");
    let status = child.wait().expect("wait");
    assert!(!status.success());
    assert!(flushed >= 500);
    let (scan, msgs) = read_bag(&path).expect("the killed file reads");
    assert!(!scan.complete, "no footer expected");
    assert!(
        msgs.len() as u64 >= flushed,
        "{} messages read, {flushed} were flushed",
        msgs.len()
    );
    let reg = teamtree_drivers::bag::full_registry().expect("registry");
    for (i, m) in msgs.iter().enumerate() {
        assert_eq!(m.log_time, i as u64);
        let js = JointState::from_payload(&reg, &m.data).expect("decodes");
        assert_eq!(js, joint_state(i as u64));
    }
    let info = bag_info(&path).expect("info");
    assert_eq!(info.messages, msgs.len() as u64);
    assert!(!info.complete);
}

fn sample_bytes() -> Vec<u8> {
    let path = tmp("fuzz-seed.mcap");
    write_sample_bag(
        &path,
        BagOptions {
            chunk_size: 700,
            ..BagOptions::default()
        },
    );
    std::fs::read(&path).expect("read")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn mcap_reader_never_panics_on_random_bytes(tail in proptest::collection::vec(any::<u8>(), 0..2000)) {
        let mut bytes = MAGIC.to_vec();
        bytes.extend(tail);
        let _ = scan_bytes(&bytes, |_, _| {});
    }

    #[test]
    fn mcap_reader_never_panics_on_mutated_files(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..20),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut bytes = sample_bytes();
        for (i, b) in edits {
            let at = i.index(bytes.len());
            bytes[at] = b;
        }
        let keep = cut.index(bytes.len() + 1);
        let mut n = 0u64;
        if let Ok(scan) = scan_bytes(&bytes[..keep], |_, _| n += 1) {
            prop_assert_eq!(scan.messages, n);
        }
    }

    #[test]
    fn cdr_decoder_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let reg = teamtree_drivers::bag::full_registry().expect("registry");
        for t in ["sensor_msgs/JointState", "sensor_msgs/CameraInfo", "sensor_msgs/Image", "sound_play/SoundRequest", "teamtree_msgs/PeerState"] {
            let _ = cdr::decode(&reg, t, &bytes);
            let _ = cdr::decode_payload(&reg, t, &bytes);
        }
    }
}

// ---- DDS: record and play ----------------------------------------------------------------

#[test]
fn play_then_record_over_dds_gives_the_same_payloads() {
    if !isolate("play_then_record_over_dds_gives_the_same_payloads") {
        return;
    }
    let src = tmp("play-src.mcap");
    let sent = write_sample_bag(&src, BagOptions::default());
    let link = DdsLink {
        domain_id: 37,
        only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
        ..DdsLink::default()
    };
    let dst = tmp("play-dst.mcap");
    let mut bag = BagWriter::create(&dst, BagOptions::default()).expect("dst");
    // One topic with its type given, one found by discovery.
    let mut rec = Recorder::new(
        &link,
        vec![
            TopicSpec::parse("/robot/joint_states:sensor_msgs/JointState").expect("spec"),
            TopicSpec::parse(PEER_STATE_TOPIC).expect("spec"),
        ],
    )
    .expect("recorder");
    let stop = Arc::new(AtomicBool::new(false));
    let player = {
        let link = link.clone();
        let src = src.clone();
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut heard = (0, 0);
            let r = play(
                &src,
                &link,
                &PlayOptions {
                    rate: 4.0,
                    lead_in: Duration::from_secs(2),
                },
                &stop,
                &mut |done, total| heard = (done, total),
            );
            r.map(|s| (s, heard))
        })
    };
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while rec.stats().messages < sent.len() as u64
        && std::time::Instant::now() < deadline
        && !(player.is_finished() && rec.poll(&mut bag).expect("poll") == 0)
    {
        if rec.poll(&mut bag).expect("poll") == 0 {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    // Samples still in flight after the player returned: keep taking for a grace period.
    let grace = std::time::Instant::now() + Duration::from_secs(2);
    while rec.stats().messages < sent.len() as u64 && std::time::Instant::now() < grace {
        if rec.poll(&mut bag).expect("poll") == 0 {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let (stats, heard) = player.join().expect("player thread").expect("play");
    assert_eq!(stats.published, sent.len() as u64, "{:?}", stats.problems);
    // The progress callback heard every message of the bag.
    assert_eq!(heard, (sent.len() as u64, sent.len() as u64));
    bag.finish().expect("finish");
    let (scan, msgs) = read_bag(&dst).expect("read dst");
    let got: Vec<(String, Vec<u8>)> = msgs
        .iter()
        .map(|m| (scan.channels[&m.channel_id].topic.clone(), m.data.clone()))
        .collect();
    let per_topic = |v: &[(String, Vec<u8>)], t: &str| -> Vec<Vec<u8>> {
        v.iter()
            .filter(|(x, _)| x == t)
            .map(|(_, d)| d.clone())
            .collect()
    };
    for t in ["/robot/joint_states", PEER_STATE_TOPIC] {
        let (g, s) = (per_topic(&got, t), per_topic(&sent, t));
        // Byte-identical, in order; RustDDS's reliable reader is known to lose the odd sample
        // of a burst (FACTS.md), so a few may be missing, never altered or reordered.
        let mut it = s.iter().enumerate();
        let mut missing = Vec::new();
        for x in &g {
            loop {
                let (i, y) = it
                    .next()
                    .expect("a recorded payload that was never sent, or out of order");
                if y == x {
                    break;
                }
                missing.push(i);
            }
        }
        missing.extend(it.map(|(i, _)| i));
        println!(
            "topic {t}: recorded {} of {}, missing {missing:?}",
            g.len(),
            s.len()
        );
        assert!(
            g.len() * 100 >= s.len() * 95,
            "topic {t}: recorded {} of {}; {:?}",
            g.len(),
            s.len(),
            rec.stats()
        );
    }
    let types: Vec<String> = scan
        .channels
        .values()
        .filter_map(|c| scan.schema_of(c.id).map(|s| s.name.clone()))
        .collect();
    assert!(
        types.contains(&"teamtree_msgs/PeerState".to_string()),
        "{types:?}"
    );
}
