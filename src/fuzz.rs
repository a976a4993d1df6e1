//! Mutation fuzzing of every parser a stranger can feed: peer states and the other CDR
//! messages from DDS, the tree notation and tree YAML, scenario and lab YAML, URDF, MCAP.
//! Each target starts from a corpus of real inputs (the shipped examples, the Baxter URDF, a
//! bag written by teamtree's own writer, messages as agents publish them) and feeds its parser
//! inputs made by random mutations of them: flipped bits, bytes set to edge values, inserted,
//! deleted and repeated runs, truncations, splices of two inputs, and for text inputs tokens of
//! its grammar. Every input must end in an acceptance or a rejection with a message: a panic
//! or an empty error is a finding, and so is one input that takes longer than a second.
//!
//! `teamtree bench fuzz --inputs 1000000` is the long run; tests/fuzz.rs a short one.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_drivers::cdr::decode_payload;
use teamtree_drivers::msg::MsgRegistry;
use teamtree_drivers::types::{Header, JointState, PeerState, RosMessage};
use teamtree_hal::Time;
use teamtree_runtime::{Agent, AgentConfig, AgentId, PeerMessage, Rng, RobotYields};
use teamtree_tree::FlatTree;

/// An input slower than this counts as a hang.
pub const HANG: Duration = Duration::from_secs(1);

/// Why a parser refused an input, or a target could not be set up: the error as it came.
pub type Failure = Box<dyn std::error::Error + Send + Sync>;

type Parse = Box<dyn Fn(&[u8]) -> Result<(), Failure>>;

/// One parser with the inputs mutations start from.
pub struct Target {
    pub name: &'static str,
    pub corpus: Vec<Vec<u8>>,
    /// Text formats also get tokens of their grammar inserted.
    pub tokens: &'static [&'static str],
    parse: Parse,
}

/// What fuzzing one target found.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct FuzzReport {
    pub target: String,
    pub inputs: u64,
    pub accepted: u64,
    pub rejected: u64,
    /// (panic message, the input) of the first few panics.
    pub panics: Vec<(String, String)>,
    pub panic_count: u64,
    /// Rejections whose message is empty.
    pub silent_rejections: u64,
    /// Inputs slower than [`HANG`].
    pub hangs: u64,
    pub slowest_ms: f64,
    pub per_input_us: f64,
}

impl FuzzReport {
    pub fn clean(&self) -> bool {
        self.panic_count == 0 && self.silent_rejections == 0 && self.hangs == 0
    }
}

const TREE_TOKENS: &[&str] = &[
    "(", ")", "AND", "THEN", "OR", "WHILE", "SKILL", "PLACE", "HOLD", "POUR", "PICK", " ", "\n",
    "then:", "and:", "- ", "place: ", "{", "}", "[", "]", "#", "\"", "\u{0}", "é",
];
const YAML_TOKENS: &[&str] = &[
    ": ",
    "- ",
    "\n",
    "  ",
    "{",
    "}",
    "[",
    "]",
    ",",
    "\"",
    "'",
    "#",
    "&a",
    "*a",
    "!!str",
    "~",
    "null",
    "1e309",
    "-1",
    "NaN",
    ".inf",
    "99999999999999999999",
    "0x10",
    "true",
    "<<: *a",
];
const XML_TOKENS: &[&str] = &[
    "<",
    ">",
    "/>",
    "</",
    "<joint",
    "<link",
    "name=\"",
    "\"",
    "type=\"revolute\"",
    "<limit",
    "lower=\"",
    "upper=\"",
    "effort=\"1\"",
    "velocity=\"",
    "<origin xyz=\"",
    "<axis xyz=\"",
    "<parent link=\"",
    "<child link=\"",
    "&amp;",
    "<!--",
    "-->",
    "NaN",
    "1e309",
    " ",
];

/// Every target, with its corpus.
pub fn targets() -> Result<Vec<Target>, Failure> {
    let reg = Arc::new(MsgRegistry::builtin().map_err(Failure::from)?);
    let mut out = vec![
        tree_target(),
        scenario_target(),
        lab_target(),
        urdf_target(),
        peer_state_target(reg.clone())?,
        cdr_target(reg)?,
    ];
    out.push(mcap_target()?);
    Ok(out)
}

fn text(b: &[u8]) -> std::borrow::Cow<'_, str> {
    String::from_utf8_lossy(b)
}

fn tree_target() -> Target {
    let corpus = [
        include_str!("../examples/tea_table.tree"),
        include_str!("../examples/tea_making.tree"),
        include_str!("../examples/sandwich.tree"),
        include_str!("../examples/frame_hold.tree"),
        include_str!("../examples/fig6_2_truth.tree"),
        include_str!("../examples/tabletop.yaml"),
        "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))",
        "(((PLACE a)OR(PLACE b))THEN((HOLD c)WHILE(PLACE d)))",
    ];
    Target {
        name: "tree (notation, YAML)",
        corpus: corpus.iter().map(|s| s.as_bytes().to_vec()).collect(),
        tokens: TREE_TOKENS,
        parse: Box::new(|b| {
            teamtree_tree::load(&text(b), "<fuzz>")
                .map(|n| {
                    // What the runtime builds from an accepted tree must not fail either.
                    let _ = FlatTree::new(&n);
                })
                .map_err(Failure::from)
        }),
    }
}

fn scenario_target() -> Target {
    let corpus = [
        include_str!("../examples/tea_table.scenario.yaml"),
        include_str!("../examples/tea_table_arms.scenario.yaml"),
        include_str!("../examples/tea_making.scenario.yaml"),
        include_str!("../examples/sandwich.scenario.yaml"),
        include_str!("../examples/tabletop.scenario.yaml"),
        include_str!("../examples/clear_table.scenario.yaml"),
    ];
    Target {
        name: "scenario YAML",
        corpus: corpus.iter().map(|s| s.as_bytes().to_vec()).collect(),
        tokens: YAML_TOKENS,
        parse: Box::new(|b| {
            crate::run::scenario::Scenario::parse(&text(b), "<fuzz>.scenario.yaml")
                .map(|_| ())
                .map_err(Failure::from)
        }),
    }
}

/// The lab file of `lab.yaml`'s documentation, and one with every optional part.
const LAB_CORPUS: &[&str] = &[
    "robot: { kind: baxter, domain: 0, only_network: [192.168.1.20], arms: [left, right] }
frames: frames.yaml
table_frame: table
cameras:
  - { name: kinect, color: /kinect2/qhd/image_color_rect, depth: /kinect2/qhd/image_depth_rect,
      info: /kinect2/qhd/camera_info, frame: kinect2_rgb_optical_frame }
objects:
  - { name: cup, marker: 3 }
  - { name: teapot, color: [200, 40, 30] }
markers: { dictionary: 4x4_50, length: 0.04 }
people: [alice]
speech: ros
board: { markers: [4, 3], marker_length: 0.08, separation: 0.04, at: [0.2, 0.0], yaw_deg: 90 }
",
    "robot: { kind: baxter, domain: 7, arms: [left], joint_state_timeout_ms: 300 }
cameras:
  - { name: hand, color: /cameras/left_hand_camera/image, info: /cameras/left_hand_camera/camera_info,
      frame: left_hand_camera, mount: left_gripper }
objects: []
speech: text
",
];

fn lab_target() -> Target {
    Target {
        name: "lab YAML",
        corpus: LAB_CORPUS.iter().map(|s| s.as_bytes().to_vec()).collect(),
        tokens: YAML_TOKENS,
        parse: Box::new(|b| {
            crate::lab::LabConfig::parse(&text(b), std::path::Path::new("/labs/fuzz/lab.yaml"))
                .map(|_| ())
                .map_err(Failure::from)
        }),
    }
}

fn urdf_target() -> Target {
    Target {
        name: "URDF",
        corpus: vec![
            teamtree_urdf::BAXTER_URDF.as_bytes().to_vec(),
            teamtree_urdf::SIX_AXIS_URDF.as_bytes().to_vec(),
        ],
        tokens: XML_TOKENS,
        parse: Box::new(|b| {
            teamtree_urdf::RobotModel::from_urdf_str(&text(b))
                .map(|_| ())
                .map_err(Failure::from)
        }),
    }
}

/// The tree the peer-state corpus is about.
fn team_tree() -> Arc<FlatTree> {
    Arc::new(FlatTree::new(
        &teamtree_tree::parse("((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)AND(PLACE milk)))")
            .unwrap_or_else(|_| teamtree_tree::Node::place("cup")),
    ))
}

/// Peer states as agents of a three-robot team publish them mid-task.
fn agent_states() -> Vec<PeerMessage> {
    let tree = team_tree();
    let names = ["robot1", "robot2", "robot3"];
    let team: std::collections::BTreeSet<AgentId> = names.iter().map(|n| AgentId::new(n)).collect();
    let mut agents: Vec<Agent> = names
        .iter()
        .map(|n| {
            Agent::new(
                AgentConfig {
                    team: Some(team.clone()),
                    ..AgentConfig::robot(n)
                },
                tree.clone(),
            )
        })
        .collect();
    let mut out = Vec::new();
    for k in 0..8u64 {
        let t = Time::from_millis(100 * k);
        let mut sent = Vec::new();
        for a in agents.iter_mut() {
            a.tick(t, &mut RobotYields);
            sent.extend(a.take_outbox());
        }
        for m in &sent {
            for a in agents.iter_mut() {
                a.receive(m.clone(), t);
            }
        }
        out.extend(sent);
    }
    out
}

/// A peer state from the wire, then into an agent: decoding, conversion and the runtime's own
/// checks must all hold.
fn peer_state_target(reg: Arc<MsgRegistry>) -> Result<Target, Failure> {
    let corpus = agent_states()
        .iter()
        .map(|m| PeerState::from(m).to_payload(&reg))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::from)?;
    let tree = team_tree();
    Ok(Target {
        name: "PeerState (CDR -> agent)",
        corpus,
        tokens: &[],
        parse: Box::new(move |b| {
            let state = PeerState::from_payload(&reg, b).map_err(Failure::from)?;
            let msg = PeerMessage::try_from(&state).map_err(Failure::from)?;
            let mut a = Agent::new(AgentConfig::robot("robot1"), tree.clone());
            // A state from "robot1" itself is ignored; hear it as a peer's.
            let msg = PeerMessage {
                from: if msg.from.as_str() == "robot1" {
                    AgentId::new("robot2")
                } else {
                    msg.from
                },
                tree_hash: tree.hash,
                ..msg
            };
            a.receive(msg, Time::ZERO);
            a.tick(Time::from_millis(100), &mut RobotYields);
            Ok(())
        }),
    })
}

/// Every message type teamtree decodes from DDS, on mutations of real payloads: the first
/// byte of an input picks the type (mutated like the rest), the others are the payload.
fn cdr_target(reg: Arc<MsgRegistry>) -> Result<Target, Failure> {
    let names: Vec<String> = reg.names().map(String::from).collect();
    let index = |t: &str| names.iter().position(|n| n == t).unwrap_or(0) as u8;
    let js = JointState {
        header: Header {
            stamp: teamtree_drivers::types::Time {
                sec: 12,
                nanosec: 5,
            },
            frame_id: "base".into(),
        },
        name: vec!["left_s0".into(), "left_s1".into()],
        position: vec![0.1, -0.2],
        velocity: vec![0.0, 0.5],
        effort: vec![],
    };
    let typed = |t: &str, payload: Vec<u8>| {
        let mut v = vec![index(t)];
        v.extend(payload);
        v
    };
    let mut corpus = vec![typed(
        JointState::TYPE,
        js.to_payload(&reg).map_err(Failure::from)?,
    )];
    for m in agent_states().iter().take(4) {
        corpus.push(typed(
            PeerState::TYPE,
            PeerState::from(m).to_payload(&reg).map_err(Failure::from)?,
        ));
    }
    Ok(Target {
        name: "CDR (every message type)",
        corpus,
        tokens: &[],
        parse: Box::new(move |b| {
            let Some((t, payload)) = b.split_first() else {
                return Err("empty input".into());
            };
            let name = &names[*t as usize % names.len().max(1)];
            decode_payload(&reg, name, payload)
                .map(|_| ())
                .map_err(Failure::from)
        }),
    })
}

/// A bag as `teamtree run --record` writes one: joint states and peer states, several chunks.
fn mcap_target() -> Result<Target, Failure> {
    use teamtree_drivers::bag::{scan_bytes, BagOptions, BagWriter};
    let dir = std::env::temp_dir().join(format!("teamtree-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(Failure::from)?;
    let path = dir.join("corpus.mcap");
    let mut w = BagWriter::create(
        &path,
        BagOptions {
            chunk_size: 2048,
            ..BagOptions::default()
        },
    )
    .map_err(Failure::from)?;
    for (i, m) in agent_states().iter().enumerate() {
        let js = JointState {
            header: Header::default(),
            name: vec!["left_s0".into()],
            position: vec![i as f64 * 0.01],
            velocity: vec![],
            effort: vec![],
        };
        let t = i as u64 * 10_000_000;
        w.write("/robot/joint_states", t, &js)
            .map_err(Failure::from)?;
        w.write_peer(t, m).map_err(Failure::from)?;
    }
    w.finish().map_err(Failure::from)?;
    let bytes = std::fs::read(&path).map_err(Failure::from)?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(Target {
        name: "MCAP",
        corpus: vec![bytes],
        tokens: &[],
        parse: Box::new(|b| scan_bytes(b, |_, _| {}).map(|_| ()).map_err(Failure::from)),
    })
}

/// One mutation of a corpus entry (sometimes several, sometimes spliced with another).
pub fn mutate(rng: &mut Rng, corpus: &[Vec<u8>], tokens: &[&str]) -> Vec<u8> {
    let mut b = corpus[rng.below(corpus.len())].clone();
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        let len = b.len();
        let at = if len == 0 { 0 } else { rng.below(len) };
        match rng.below(if tokens.is_empty() { 7 } else { 8 }) {
            0 if len > 0 => b[at] ^= 1 << rng.below(8),
            1 if len > 0 => b[at] = [0u8, 0xff, 0x7f, 0x80, 0x01, b'9'][rng.below(6)],
            2 => {
                let n = 1 + rng.below(8);
                let junk: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
                b.splice(at..at, junk);
            }
            3 if len > 0 => {
                let end = (at + 1 + rng.below(64)).min(len);
                b.drain(at..end);
            }
            4 if len > 0 => {
                let end = (at + 1 + rng.below(64)).min(len);
                let run = b[at..end].to_vec();
                let times = 1 + rng.below(16);
                for _ in 0..times {
                    b.splice(at..at, run.iter().copied());
                }
            }
            5 => b.truncate(if len == 0 { 0 } else { rng.below(len) }),
            6 => {
                let other = &corpus[rng.below(corpus.len())];
                let cut = if other.is_empty() {
                    0
                } else {
                    rng.below(other.len())
                };
                b.truncate(at);
                b.extend_from_slice(&other[cut..]);
            }
            _ if !tokens.is_empty() => {
                let t = tokens[rng.below(tokens.len())];
                let at = floor_char_boundary(&b, at);
                b.splice(at..at, t.bytes());
            }
            _ => {}
        }
    }
    b
}

/// The nearest position at or before `at` that does not split a UTF-8 sequence.
fn floor_char_boundary(b: &[u8], at: usize) -> usize {
    let mut i = at.min(b.len());
    while i > 0 && i < b.len() && (b[i] & 0xC0) == 0x80 {
        i -= 1;
    }
    i
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// Feed `target` its corpus and then `inputs` mutations (seeded); `progress` gets the count
/// done every thousand inputs.
pub fn fuzz(target: &Target, inputs: u64, seed: u64, progress: &mut dyn FnMut(u64)) -> FuzzReport {
    let mut rng = Rng::new(seed).fork(target.name);
    let mut r = FuzzReport {
        target: target.name.to_string(),
        ..FuzzReport::default()
    };
    let started = Instant::now();
    // The panic hook would print every caught panic; the report lists them instead.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let total = inputs + target.corpus.len() as u64;
    for k in 0..total {
        let input = match target.corpus.get(k as usize) {
            Some(c) => c.clone(),
            None => mutate(&mut rng, &target.corpus, target.tokens),
        };
        let t0 = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| (target.parse)(&input)));
        let took = t0.elapsed();
        r.slowest_ms = r.slowest_ms.max(took.as_secs_f64() * 1e3);
        if took > HANG {
            r.hangs += 1;
        }
        match outcome {
            Ok(Ok(())) => r.accepted += 1,
            Ok(Err(e)) => {
                r.rejected += 1;
                if e.to_string().trim().is_empty() {
                    r.silent_rejections += 1;
                }
            }
            Err(p) => {
                r.panic_count += 1;
                if r.panics.len() < 5 {
                    let shown: String = text(&input).chars().take(400).collect();
                    r.panics.push((panic_text(p.as_ref()), shown));
                }
            }
        }
        r.inputs += 1;
        if r.inputs % 1000 == 0 {
            progress(r.inputs);
        }
    }
    std::panic::set_hook(hook);
    r.per_input_us = started.elapsed().as_secs_f64() * 1e6 / r.inputs.max(1) as f64;
    r
}
