//! `teamtree agent` processes for the multi-process DDS tests: start them (optionally through a
//! prefix such as `ip netns exec h1`), collect every stdout line as it comes with the time it
//! arrived, and check what they did against the team invariants
//! ([`teamtree_runtime::invariants::check_run`]) on one time line.
//!
//! Every agent prints `<t> <name> up: … epoch <unix seconds>`, the epoch being its clock's zero;
//! its other lines carry seconds since that epoch, so `epoch + t` puts all agents of one machine on
//! one clock.

#![allow(dead_code)] // each test binary uses its own part

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_hal::Time;
use teamtree_runtime::invariants::check_run;
use teamtree_runtime::{AgentId, AgentKind, Execution, Outcome};
use teamtree_tree::{FlatTree, NodeId};

/// One line of one agent, with when the test read it.
#[derive(Debug, Clone)]
pub struct Line {
    pub at: Instant,
    pub agent: usize,
    pub text: String,
}

/// A team of agent processes.
pub struct Team {
    pub names: Vec<String>,
    children: Vec<Option<Child>>,
    tx: mpsc::Sender<Line>,
    rx: mpsc::Receiver<Line>,
    pub lines: Vec<Line>,
    /// When each agent was killed by [`Team::kill`] (its last moment on the time line).
    pub killed: BTreeMap<usize, f64>,
}

/// How to start one agent.
#[derive(Debug, Clone)]
pub struct Spec {
    pub name: String,
    /// Put before the agent's executable (e.g. `["ip", "netns", "exec", "h1"]`).
    pub prefix: Vec<String>,
    pub args: Vec<String>,
}

impl Team {
    pub fn start(specs: &[Spec]) -> Team {
        let mut team = Team::empty();
        for s in specs {
            team.spawn(s);
        }
        team
    }

    /// A team with nobody in it yet; [`Team::spawn`] adds members.
    pub fn empty() -> Team {
        let (tx, rx) = mpsc::channel();
        Team {
            names: Vec::new(),
            children: Vec::new(),
            tx,
            rx,
            lines: Vec::new(),
            killed: BTreeMap::new(),
        }
    }

    /// Start one more agent; its lines are read like the others'. Returns its index.
    pub fn spawn(&mut self, s: &Spec) -> usize {
        let i = self.children.len();
        let exe = env!("CARGO_BIN_EXE_teamtree");
        let mut cmd = match s.prefix.split_first() {
            Some((first, rest)) => {
                let mut c = Command::new(first);
                c.args(rest).arg(exe);
                c
            }
            None => Command::new(exe),
        };
        let mut child = cmd
            .arg("agent")
            .args(["--name", &s.name])
            .args(&s.args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn agent");
        let out = child.stdout.take().expect("agent stdout");
        let err = child.stderr.take().expect("agent stderr");
        let tx_out = self.tx.clone();
        std::thread::spawn(move || {
            for l in BufReader::new(out).lines().map_while(Result::ok) {
                let line = Line {
                    at: Instant::now(),
                    agent: i,
                    text: l,
                };
                if tx_out.send(line).is_err() {
                    break;
                }
            }
        });
        let tx_err = self.tx.clone();
        std::thread::spawn(move || {
            for l in BufReader::new(err).lines().map_while(Result::ok) {
                let line = Line {
                    at: Instant::now(),
                    agent: i,
                    text: format!("stderr: {l}"),
                };
                if tx_err.send(line).is_err() {
                    break;
                }
            }
        });
        self.children.push(Some(child));
        self.names.push(s.name.clone());
        i
    }

    /// Wait (at most `timeout`) for a line that `want` accepts; returns it. Every line read on
    /// the way is kept in `lines`.
    pub fn wait_for(&mut self, timeout: Duration, want: impl Fn(&Line) -> bool) -> Option<Line> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.checked_duration_since(Instant::now())?;
            match self.rx.recv_timeout(left) {
                Ok(l) => {
                    self.lines.push(l.clone());
                    if want(&l) {
                        return Some(l);
                    }
                }
                Err(_) => return None,
            }
        }
    }

    /// SIGKILL agent `i` now; returns the moment on the agents' time line (Unix seconds).
    pub fn kill(&mut self, i: usize) -> f64 {
        let at = unix_now();
        if let Some(mut c) = self.children[i].take() {
            c.kill().expect("SIGKILL the agent");
            let _ = c.wait();
        }
        self.killed.insert(i, at);
        at
    }

    /// Wait for every live agent to exit (at most `timeout` overall; stragglers are killed and
    /// count as failures); returns the exit codes (`None` for killed ones) and keeps every line.
    pub fn finish(&mut self, timeout: Duration) -> Vec<Option<i32>> {
        let deadline = Instant::now() + timeout;
        let mut codes = vec![None; self.children.len()];
        for (i, slot) in self.children.iter_mut().enumerate() {
            let Some(c) = slot.as_mut() else { continue };
            loop {
                match c.try_wait().expect("agent status") {
                    Some(s) => {
                        codes[i] = s.code();
                        break;
                    }
                    None if Instant::now() > deadline => {
                        let _ = c.kill();
                        let _ = c.wait();
                        codes[i] = Some(-9);
                        break;
                    }
                    None => std::thread::sleep(Duration::from_millis(50)),
                }
            }
            *slot = None;
        }
        // The reader threads end with the processes; take what is left.
        while let Ok(l) = self.rx.recv_timeout(Duration::from_millis(300)) {
            self.lines.push(l);
        }
        codes
    }

    pub fn dump(&self) {
        for l in &self.lines {
            println!("[{}] {}", self.names[l.agent], l.text);
        }
    }

    /// Lines of agent `i`, in order.
    pub fn lines_of(&self, i: usize) -> impl Iterator<Item = &str> {
        self.lines
            .iter()
            .filter(move |l| l.agent == i)
            .map(|l| l.text.as_str())
    }
}

pub fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// `<seconds> <agent> <rest>` -> (seconds, rest), for lines of agent `name`.
pub fn parse<'a>(text: &'a str, name: &str) -> Option<(f64, &'a str)> {
    let mut parts = text.splitn(3, ' ');
    let t: f64 = parts.next()?.parse().ok()?;
    (parts.next()? == name).then_some(())?;
    Some((t, parts.next()?))
}

/// The epoch an agent printed on its `up` line.
pub fn epoch_of(team: &Team, i: usize) -> Option<f64> {
    team.lines_of(i)
        .filter_map(|l| parse(l, &team.names[i]))
        .find_map(|(_, rest)| rest.rsplit_once("epoch ")?.1.trim().parse().ok())
}

/// Every behavior run by every agent, on one time line (seconds since `t0`, Unix seconds):
/// `started` to `finished` (Done) or `aborted` (Aborted); a start with no end is Killed at the
/// kill time (or Unfinished at the agent's last line).
pub fn executions(team: &Team, tree: &FlatTree, t0: f64) -> Vec<Execution> {
    let by_label: BTreeMap<String, NodeId> = tree
        .behaviors
        .iter()
        .map(|b| (tree.label(*b), *b))
        .collect();
    let at = |s: f64| Time::from_secs_f64((s - t0).max(0.0));
    let mut out = Vec::new();
    for (i, name) in team.names.iter().enumerate() {
        let epoch = epoch_of(team, i).expect("agent printed its epoch");
        let mut open: Option<(NodeId, f64)> = None;
        let mut last = epoch;
        for (t, rest) in team.lines_of(i).filter_map(|l| parse(l, name)) {
            let t = epoch + t;
            last = t;
            let label = |p: &str| -> Option<NodeId> {
                let what = rest.strip_prefix(p)?;
                let what = what.split(" (").next().unwrap_or(what);
                by_label.get(what).copied()
            };
            if let Some(n) = label("started ") {
                open = Some((n, t));
            } else if let Some(n) = label("finished ") {
                let (node, start) = open.take().filter(|(o, _)| *o == n).unwrap_or((n, t));
                out.push(Execution {
                    node,
                    agent: AgentId::new(name),
                    start: at(start),
                    end: at(t),
                    outcome: Outcome::Done,
                });
            } else if let Some(n) = label("aborted ").or_else(|| label("failed ")) {
                // Stopped, or given up (a fault, a start the arm refused): over, not done.
                if let Some((node, start)) = open.take().filter(|(o, _)| *o == n) {
                    out.push(Execution {
                        node,
                        agent: AgentId::new(name),
                        start: at(start),
                        end: at(t),
                        outcome: Outcome::Aborted,
                    });
                }
            }
        }
        if let Some((node, start)) = open {
            let (end, outcome) = match team.killed.get(&i) {
                Some(k) => (*k, Outcome::Killed),
                None => (last, Outcome::Unfinished),
            };
            out.push(Execution {
                node,
                agent: AgentId::new(name),
                start: at(start),
                end: at(end),
                outcome,
            });
        }
    }
    out
}

/// The invariant violations of what the team did (`completed`: every survivor said task done).
pub fn violations(team: &Team, tree: &Arc<FlatTree>, completed: bool) -> Vec<String> {
    violations_with_people(team, tree, &[], completed)
}

/// [`violations`] for a team where `people` are human members (`teamtree agent --human`):
/// a robot and a person on one behavior is allowed where a robot's line reports the
/// collision and how the dialogue settled it.
pub fn violations_with_people(
    team: &Team,
    tree: &Arc<FlatTree>,
    people: &[&str],
    completed: bool,
) -> Vec<String> {
    let t0 = (0..team.names.len())
        .filter_map(|i| epoch_of(team, i))
        .fold(f64::INFINITY, f64::min);
    let execs = executions(team, tree, t0);
    let kinds: BTreeMap<AgentId, AgentKind> = team
        .names
        .iter()
        .map(|n| {
            let kind = if people.contains(&n.as_str()) {
                AgentKind::Human
            } else {
                AgentKind::Robot
            };
            (AgentId::new(n), kind)
        })
        .collect();
    check_run(
        tree,
        &execs,
        &collisions(team, tree, t0),
        &BTreeMap::new(),
        &kinds,
        Duration::ZERO,
        completed,
    )
}

/// The collisions the robots report, `<robot> collision with <person> on <label>
/// (<resolution>; found at <t>)`, on the time line of [`executions`], at when they were found.
pub fn collisions(
    team: &Team,
    tree: &FlatTree,
    t0: f64,
) -> Vec<(
    teamtree_runtime::Collision,
    teamtree_runtime::CollisionResolution,
)> {
    use teamtree_runtime::{Collision, CollisionResolution};
    let by_label: BTreeMap<String, NodeId> = tree
        .behaviors
        .iter()
        .map(|b| (tree.label(*b), *b))
        .collect();
    let mut out = Vec::new();
    for (i, name) in team.names.iter().enumerate() {
        let Some(epoch) = epoch_of(team, i) else {
            continue;
        };
        for (t, rest) in team.lines_of(i).filter_map(|l| parse(l, name)) {
            let Some((human, tail)) = rest
                .strip_prefix("collision with ")
                .and_then(|r| r.split_once(" on "))
            else {
                continue;
            };
            let Some((label, how)) = tail.split_once(" (") else {
                continue;
            };
            // "<resolution>; found at <t>": the dialogue is about the overlap it was found in.
            let (how, found) = match how.trim_end_matches(')').split_once("; found at ") {
                Some((how, found)) => (how, found.parse().unwrap_or(t)),
                None => (how.trim_end_matches(')'), t),
            };
            let (Some(node), resolution) = (
                by_label.get(label).copied(),
                match how {
                    "RobotContinues" => CollisionResolution::RobotContinues,
                    "HumanContinues" => CollisionResolution::HumanContinues,
                    _ => continue,
                },
            ) else {
                continue;
            };
            out.push((
                Collision {
                    at: Time::from_secs_f64((epoch + found - t0).max(0.0)),
                    robot: AgentId::new(name),
                    robot_node: node,
                    human: AgentId::new(human),
                    human_node: node,
                    episode: 0,
                },
                resolution,
            ));
        }
    }
    out
}

/// How many times each behavior was finished, by label.
pub fn finished_counts(team: &Team) -> BTreeMap<String, Vec<String>> {
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (i, name) in team.names.iter().enumerate() {
        for (_, rest) in team.lines_of(i).filter_map(|l| parse(l, name)) {
            if let Some(b) = rest.strip_prefix("finished ") {
                out.entry(b.to_string()).or_default().push(name.clone());
            }
        }
    }
    out
}

/// `teamtree twin serve SCENARIO ARGS...`, once it is up (it says so when its files are written
/// and DDS is open); every line it prints on stderr goes to this test's stderr and to the
/// returned channel.
pub fn serve_twin(
    scenario: &str,
    args: &[String],
) -> (ServedTwin, std::sync::mpsc::Receiver<String>) {
    let mut twin = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(["twin", "serve", scenario])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start teamtree twin serve");
    let mut lines = BufReader::new(twin.stderr.take().expect("stderr")).lines();
    assert!(
        lines
            .by_ref()
            .map_while(Result::ok)
            .any(|l| l.contains("Ctrl-C to stop")),
        "twin serve did not start"
    );
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        for l in lines.map_while(Result::ok) {
            eprintln!("twin: {l}");
            let _ = tx.send(l);
        }
    });
    (ServedTwin(Some(twin)), rx)
}

/// A running `teamtree twin serve`. Dropped before [`stop_twin`] (a test that failed on the way)
/// it is killed: otherwise it runs on for its whole `--duration`, on the cores of later tests.
pub struct ServedTwin(Option<Child>);

impl Drop for ServedTwin {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Stop twin serve (SIGINT) and read its JSON report: where its physics put every object.
pub fn stop_twin(mut served: ServedTwin) -> serde_json::Value {
    let twin = served.0.take().expect("twin serve is running");
    let killed = Command::new("kill")
        .args(["-INT", &twin.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let out = twin.wait_with_output().expect("twin report");
    let report: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("the twin's JSON report");
    println!("twin report: {report}");
    report
}
