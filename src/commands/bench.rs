use super::CliError;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_hal::Time;
use teamtree_runtime::{simulate, Agent, AgentConfig, AgentId, AgentKind, RobotYields, SimConfig};
use teamtree_tree::{FlatTree, Goal, Node};

/// Benchmarks. Figures go to standard output, one line each.
#[derive(clap::Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: BenchWhat,
}

#[derive(clap::Subcommand)]
pub enum BenchWhat {
    /// Cost of one agent's update loop against tree size (10 … 10 000 behaviors).
    Tick {
        /// Tree sizes in behaviors.
        #[arg(long, value_delimiter = ',', default_value = "10,100,1000,10000")]
        sizes: Vec<usize>,
        /// Ticks measured per size.
        #[arg(long, default_value_t = 300)]
        ticks: usize,
        /// One JSON document on standard output: `sizes`, one entry per size with
        /// behaviors, nodes, ticks, tick_mean_us, tick_median_us, pass_mean_us,
        /// pass_median_us.
        #[arg(long)]
        json: bool,
    },
    /// Teams finishing one tree: wall time, simulated time, messages.
    Team {
        #[arg(long, default_value_t = 1000)]
        behaviors: usize,
        #[arg(long, value_delimiter = ',', default_value = "2,8")]
        agents: Vec<usize>,
        #[arg(long, default_value_t = 0.0)]
        loss: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Robots choose by expected finish times (the time-aware allocation).
        #[arg(long)]
        time_aware: bool,
        /// One JSON document on standard output: `runs`, one per team size with agents,
        /// behaviors, completed, simulated_s, wall_s, ticks, published, delivered,
        /// published_per_agent_per_s, violations.
        #[arg(long)]
        json: bool,
    },
    /// IK success and time in the TRAC-IK protocol (one line per arm), and Ruckig timing figures.
    Ik(super::kinematics::BenchIkArgs),
    /// Perception per frame (hand, color blobs, ArUco) on synthetic frames, OpenCV on one thread.
    Perception(super::perceive::BenchPerceptionArgs),
    /// Intent inference over simulated reaches: how often and how early the right object is found.
    Intent(super::perceive::BenchIntentArgs),
    /// The example scenarios on the twin: team vs robots alone vs people alone, idle time,
    /// collisions per sub-task, twin speed per backend and camera mode.
    Scenarios(super::bench_scenarios::BenchScenariosArgs),
    /// The live view under load: N agents on an M-behavior tree; latency from a state change
    /// to a client of the event stream (median, p99) and the server's CPU.
    View(super::bench_view::BenchViewArgs),
    /// Peer-state latency between two processes over DDS (median, p99).
    PeerLatency(super::bench_peer::PeerLatencyArgs),
    /// MuJoCo offscreen rendering per frame (colour + depth) by size and quality, where the
    /// time goes, and MuJoCo's Python renderer on the same scene (--python).
    Render(super::bench_render::BenchRenderArgs),
    /// Mutation fuzzing of every parser a stranger can feed (peer states and other CDR
    /// messages, tree notation and YAML, scenario and lab YAML, URDF, MCAP): panics, empty
    /// errors and hangs (an input over 1 s) per parser. Exit 1 on any finding.
    Fuzz {
        /// Mutated inputs per parser (after its corpus).
        #[arg(long, default_value_t = 1_000_000)]
        inputs: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Only the parsers whose name contains this (e.g. URDF, MCAP, PeerState).
        #[arg(long)]
        only: Option<String>,
        /// One JSON document (a list of reports) on standard output.
        #[arg(long)]
        json: bool,
    },
}

/// A tree of `n` behaviors: groups of five alternate AND and THEN, and the groups of a level
/// alternate too, so activation spreads through every kind of node.
pub fn bench_tree(n: usize) -> Node {
    let mut level: Vec<Node> = (0..n.max(2))
        .map(|i| Node::place(&format!("obj{i}")))
        .collect();
    let mut depth = 0;
    while level.len() > 1 {
        let goal = if depth % 2 == 0 {
            Goal::And
        } else {
            Goal::Then
        };
        let mut next = Vec::new();
        let mut it = level.into_iter().peekable();
        while it.peek().is_some() {
            let mut group: Vec<Node> = it.by_ref().take(5).collect();
            if group.len() == 1 {
                if let Some(last) = next.pop() {
                    match last {
                        Node {
                            kind:
                                teamtree_tree::NodeKind::Goal {
                                    goal: g,
                                    mut children,
                                },
                            pos,
                        } => {
                            children.append(&mut group);
                            next.push(Node {
                                kind: teamtree_tree::NodeKind::Goal { goal: g, children },
                                pos,
                            });
                        }
                        other => {
                            group.insert(0, other);
                            next.push(Node::goal(goal, group));
                        }
                    }
                } else {
                    next.push(group.remove(0));
                }
            } else {
                next.push(Node::goal(goal, group));
            }
        }
        level = next;
        depth += 1;
    }
    level.remove(0)
}

pub fn run(a: &BenchArgs) -> Result<ExitCode, CliError> {
    Ok(match &a.what {
        BenchWhat::Tick { sizes, ticks, json } => bench_tick(sizes, *ticks, *json)?,
        BenchWhat::Team {
            behaviors,
            agents,
            loss,
            seed,
            time_aware,
            json,
        } => bench_team(
            &TeamBench {
                behaviors: *behaviors,
                loss: *loss,
                seed: *seed,
                time_aware: *time_aware,
            },
            agents,
            *json,
        )?,
        BenchWhat::Perception(a) => super::perceive::bench_perception(a)?,
        BenchWhat::Intent(a) => super::perceive::bench_intent(a)?,
        BenchWhat::Scenarios(a) => super::bench_scenarios::bench_scenarios(a)?,
        BenchWhat::PeerLatency(a) => {
            super::bench_peer::check(a)?;
            super::bench_peer::run(a, &["bench", "peer-latency"]).map_err(CliError::runtime)?
        }
        BenchWhat::Render(a) => super::bench_render::run(a)?,
        BenchWhat::View(a) => super::bench_view::run(a)?,
        BenchWhat::Fuzz {
            inputs,
            seed,
            only,
            json,
        } => bench_fuzz(*inputs, *seed, only.as_deref(), *json)?,
        BenchWhat::Ik(a) => super::kinematics::bench_ik(a).map(|()| ExitCode::SUCCESS)?,
    })
}

/// Prints `doc` as the one JSON document on standard output.
pub fn print_json(doc: &serde_json::Value) -> Result<(), CliError> {
    println!(
        "{}",
        serde_json::to_string_pretty(doc).map_err(CliError::runtime)?
    );
    Ok(())
}

fn bench_tick(sizes: &[usize], ticks: usize, json: bool) -> Result<ExitCode, CliError> {
    let mut base: Option<(usize, f64)> = None;
    let mut rows = Vec::new();
    let pb = super::progress::bar(sizes.len() as u64, "tree sizes");
    for &n in sizes {
        pb.set_message(format!("{n} behaviors"));
        let tree = Arc::new(FlatTree::new(&bench_tree(n)));
        let mut me = Agent::new(
            AgentConfig {
                team: None,
                discovery: Duration::ZERO,
                ..AgentConfig::robot("robot1")
            },
            tree.clone(),
        );
        let mut peer = Agent::new(
            AgentConfig {
                team: None,
                discovery: Duration::ZERO,
                ..AgentConfig::robot("robot2")
            },
            tree.clone(),
        );
        let mut hook = RobotYields;
        // Warm up into a realistic state: a peer working, this agent claiming.
        let mut t = Time::ZERO;
        for _ in 0..5 {
            peer.tick(t, &mut hook);
            if let Some(m) = peer.take_outbox() {
                me.receive(m, t);
            }
            me.tick(t, &mut hook);
            if let Some(m) = me.take_outbox() {
                peer.receive(m, t);
            }
            t = t + Duration::from_millis(100);
        }
        let mut samples = Vec::with_capacity(ticks);
        for _ in 0..ticks {
            if let Some(m) = peer.take_outbox() {
                me.receive(m, t);
            }
            let start = Instant::now();
            std::hint::black_box(me.tick(t, &mut hook));
            samples.push(start.elapsed().as_secs_f64() * 1e6);
            me.take_changes();
            me.take_events();
            me.take_outbox();
            peer.tick(t, &mut hook);
            t = t + Duration::from_millis(100);
        }
        samples.sort_by(f64::total_cmp);
        let mean = samples.iter().sum::<f64>() / samples.len().max(1) as f64;
        let median = samples.get(samples.len() / 2).copied().unwrap_or(0.0);
        let per = base
            .map(|(bn, bm)| {
                format!(
                    ", {:.2}x the {bn}-behavior cost per behavior",
                    (mean / n as f64) / (bm / bn as f64)
                )
            })
            .unwrap_or_default();
        let (pass_mean, pass_median) = bench_member_pass(&tree, ticks)?;
        rows.push(serde_json::json!({
            "behaviors": n,
            "nodes": tree.len(),
            "ticks": ticks,
            "tick_mean_us": mean,
            "tick_median_us": median,
            "pass_mean_us": pass_mean,
            "pass_median_us": pass_median,
        }));
        base.get_or_insert((n, mean));
        pb.inc(1);
        if json {
            continue;
        }
        pb.suspend(|| println!("tick {n} behaviors ({} nodes): mean {mean:.1} us, median {median:.1} us ({ticks} ticks){per}; member loop pass (receive, observe, tick, execute, publish): mean {pass_mean:.1} us, median {pass_median:.1} us", tree.len()));
    }
    pb.finish_and_clear();
    if json {
        print_json(&serde_json::json!({ "sizes": rows }))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// One pass of the shared member loop (`teamtree_runtime::Member`: receive, observe, tick,
/// execute, publish) with a timed executor over the in-process network, against a peer that
/// works too; (mean, median) microseconds.
fn bench_member_pass(tree: &Arc<FlatTree>, ticks: usize) -> Result<(f64, f64), CliError> {
    use teamtree_hal::Clock;
    use teamtree_runtime::{InProcNetwork, LinkConfig, Member, Rng, TimedExecutor};
    let clock = Arc::new(teamtree_hal::SimClock::new());
    let net = InProcNetwork::new(LinkConfig::default(), 1, clock.clone());
    let rng = Rng::new(1);
    let mut members = Vec::new();
    for name in ["robot1", "robot2"] {
        let mut agent = Agent::new(
            AgentConfig {
                team: None,
                discovery: Duration::ZERO,
                ..AgentConfig::robot(name)
            },
            tree.clone(),
        );
        let exec = TimedExecutor::new(&mut agent, (50.0, 100.0), &mut rng.fork(name))
            .map_err(CliError::runtime)?;
        members.push(Member::new(
            agent,
            net.endpoint(&teamtree_runtime::AgentId::new(name)),
            exec,
        ));
    }
    let mut hook = RobotYields;
    let mut samples = Vec::with_capacity(ticks);
    for k in 0..ticks + 5 {
        let t = clock.now();
        for (i, m) in members.iter_mut().enumerate() {
            let start = Instant::now();
            m.receive(t).map_err(CliError::runtime)?;
            m.observe(&[], t);
            m.decide(t, &mut hook).map_err(CliError::runtime)?;
            m.progress(t).map_err(CliError::runtime)?;
            m.publish().map_err(CliError::runtime)?;
            if i == 0 && k >= 5 {
                samples.push(start.elapsed().as_secs_f64() * 1e6);
            }
            m.agent.take_changes();
            m.agent.take_events();
        }
        clock.advance(Duration::from_millis(100));
    }
    samples.sort_by(f64::total_cmp);
    let mean = samples.iter().sum::<f64>() / samples.len().max(1) as f64;
    let median = samples.get(samples.len() / 2).copied().unwrap_or(0.0);
    Ok((mean, median))
}

/// What `bench team` runs, for every team size.
struct TeamBench {
    behaviors: usize,
    loss: f64,
    seed: u64,
    time_aware: bool,
}

fn bench_team(b: &TeamBench, agents: &[usize], json: bool) -> Result<ExitCode, CliError> {
    let TeamBench {
        behaviors,
        loss,
        seed,
        time_aware,
    } = *b;
    let tree = Arc::new(FlatTree::new(&bench_tree(behaviors)));
    let pb = super::progress::bar(agents.len() as u64, "team runs");
    let mut lines = Vec::new();
    let mut runs = Vec::new();
    for &n in agents {
        let team: Vec<(AgentId, AgentKind)> = (1..=n)
            .map(|i| (AgentId(format!("robot{i}")), AgentKind::Robot))
            .collect();
        let cfg = SimConfig {
            seed,
            link: teamtree_runtime::LinkConfig {
                loss,
                ..Default::default()
            },
            time_aware: time_aware.then(teamtree_runtime::AllocationConfig::default),
            ..SimConfig::default()
        };
        let start = Instant::now();
        let r = simulate(&tree, &team, &cfg).map_err(CliError::runtime)?;
        let wall = start.elapsed().as_secs_f64();
        pb.inc(1);
        runs.push(serde_json::json!({
            "agents": n,
            "behaviors": behaviors,
            "completed": r.completed,
            "simulated_s": r.end.as_secs_f64(),
            "wall_s": wall,
            "ticks": r.ticks,
            "published": r.network.0,
            "delivered": r.network.1,
            "published_per_agent_per_s": r.network.0 as f64 / n as f64 / r.end.as_secs_f64().max(1e-9),
            "violations": r.violations.len(),
        }));
        lines.push(format!(
            "team {n} agents, {behaviors} behaviors: {} in {:.1} s simulated, {wall:.2} s wall, {} ticks, {} messages published ({:.1} per agent per simulated s), {} delivered, violations {}",
            if r.completed { "completed" } else { "NOT completed" },
            r.end.as_secs_f64(),
            r.ticks,
            r.network.0,
            r.network.0 as f64 / n as f64 / r.end.as_secs_f64().max(1e-9),
            r.network.1,
            r.violations.len()
        ));
    }
    pb.finish_and_clear();
    if json {
        print_json(&serde_json::json!({ "runs": runs }))?;
        return Ok(ExitCode::SUCCESS);
    }
    for l in lines {
        println!("{l}");
    }
    Ok(ExitCode::SUCCESS)
}

fn bench_fuzz(
    inputs: u64,
    seed: u64,
    only: Option<&str>,
    json: bool,
) -> Result<ExitCode, CliError> {
    let targets: Vec<_> = teamtree::fuzz::targets()
        .map_err(CliError::runtime)?
        .into_iter()
        .filter(|t| only.is_none_or(|o| t.name.to_lowercase().contains(&o.to_lowercase())))
        .collect();
    if targets.is_empty() {
        return Err(format!(
            "--only {}: no parser by that name",
            only.unwrap_or_default()
        )
        .into());
    }
    let mut reports = Vec::new();
    for t in &targets {
        let pb = super::progress::bar(inputs + t.corpus.len() as u64, "fuzz inputs");
        pb.set_message(t.name);
        let r = teamtree::fuzz::fuzz(t, inputs, seed, &mut |n| pb.set_position(n));
        pb.finish_and_clear();
        if !json {
            println!(
                "fuzz {:28} {:>9} inputs ({:>8} accepted, {:>9} rejected): {} panics, {} empty errors, {} hangs; {:.1} us per input, slowest {:.1} ms",
                r.target,
                r.inputs,
                r.accepted,
                r.rejected,
                r.panic_count,
                r.silent_rejections,
                r.hangs,
                r.per_input_us,
                r.slowest_ms
            );
            for (msg, input) in &r.panics {
                println!("  panic: {msg}\n  on: {input:?}");
            }
        }
        reports.push(r);
    }
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&reports).map_err(CliError::runtime)?
        );
    }
    Ok(if reports.iter().all(|r| r.clean()) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_trees_have_the_asked_size_and_are_valid() {
        for n in [2, 10, 11, 100, 1001] {
            let t = bench_tree(n);
            assert_eq!(t.behaviors().len(), n);
            assert_eq!(teamtree_tree::validate(&t), Ok(()));
        }
    }
}
