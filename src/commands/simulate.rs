use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use teamtree_runtime::{
    simulate, svg, AgentId, AgentKind, Cut, DialoguePolicy, LinkConfig, Outcome, Restart,
    SimConfig, SimReport,
};
use teamtree_tree::FlatTree;

/// Run a team on the abstract runtime: every agent runs its own copy of the tree and the real
/// claim protocol over an in-process network; behaviors take random durations; no physics.
#[derive(clap::Args)]
#[command(
    after_help = "Agents whose name starts with 'human' are simulated people: they pick behaviors \
themselves (sometimes without looking at the robot), and the robot settles each collision by dialogue. \
Agents whose name starts with 'witness' only vote (a lab PC that gives a pair of robots a majority).\n\n\
Examples:\n  teamtree simulate '((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))' --agents robot1,robot2\n  \
teamtree simulate examples/tea_table.tree --agents robot1,human1 --svg timeline.svg\n  \
teamtree simulate examples/tabletop.yaml --agents robot1,robot2,robot3 --loss 0.3 --kill robot1@5 --json\n  \
teamtree simulate examples/tabletop.yaml --agents robot1,robot2,robot3 --cut robot1@2..14 --restart robot2@16+1\n\n\
A robot starts a behavior only on the grants of a majority of the robots (planner/runtime/PROTOCOL.md): \
the side of a cut without one stops within the lease (4 s) and starts nothing until it heals; two robots \
need --primary to go on alone."
)]
pub struct SimulateArgs {
    /// The task tree: notation or a file.
    pub tree: String,
    /// Comma-separated agent names.
    #[arg(long, value_delimiter = ',', default_value = "robot1,robot2")]
    pub agents: Vec<String>,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Probability that one peer-state message to one receiver is lost (0..1).
    #[arg(long, default_value_t = 0.0)]
    pub loss: f64,
    /// Network delay range in milliseconds, MIN..MAX.
    #[arg(long, default_value = "1..20", value_parser = parse_range)]
    pub delay_ms: (f64, f64),
    /// Behavior duration range in seconds, MIN..MAX (drawn per agent and behavior).
    #[arg(long, default_value = "2..6", value_parser = parse_range)]
    pub durations: (f64, f64),
    /// Kill an agent at a time: NAME@SECONDS (repeatable).
    #[arg(long, value_parser = parse_kill)]
    pub kill: Vec<(String, f64)>,
    /// Cut robots off from the other robots: NAME[+NAME...]@FROM..UNTIL seconds (repeatable).
    #[arg(long, value_parser = parse_cut)]
    pub cut: Vec<Cut>,
    /// The same, one way: what those robots send is lost, they still hear the others.
    #[arg(long, value_parser = parse_cut)]
    pub one_way_cut: Vec<Cut>,
    /// Restart an agent's process: NAME@SECONDS+DOWN (it comes back DOWN seconds later as a
    /// new incarnation; repeatable).
    #[arg(long, value_parser = parse_restart)]
    pub restart: Vec<Restart>,
    /// The robot whose vote breaks a tie (a pair of robots without a witness).
    #[arg(long)]
    pub primary: Option<String>,
    /// Probability that one message to one receiver arrives twice (0..1).
    #[arg(long, default_value_t = 0.0)]
    pub duplicate: f64,
    /// Robots see done behaviors in the world after this many milliseconds (camera); off by
    /// default, so only messages tell them.
    #[arg(long)]
    pub perception_ms: Option<u64>,
    /// How simulated people answer "Should I grab the X?": let-robot, keep-it, or a probability of yes.
    #[arg(long, default_value = "0.5", value_parser = parse_dialogue)]
    pub dialogue: DialoguePolicy,
    /// Probability that a person notices the robot already on what they reach for.
    #[arg(long, default_value_t = 0.7)]
    pub notice: f64,
    /// Give up after this many simulated seconds (default: from the tree size).
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Write a timing diagram (one panel per agent, like the seed's Fig. 4.5).
    #[arg(long)]
    pub svg: Option<std::path::PathBuf>,
    /// Print one JSON object instead of the readable timeline.
    #[arg(long)]
    pub json: bool,
}

impl SimulateArgs {
    /// The defaults of the command line for `tree` and `agents`.
    pub fn for_tree(tree: &str, agents: &[String], seed: u64) -> SimulateArgs {
        SimulateArgs {
            tree: tree.to_string(),
            agents: agents.to_vec(),
            seed,
            loss: 0.0,
            delay_ms: (1.0, 20.0),
            durations: (2.0, 6.0),
            kill: Vec::new(),
            cut: Vec::new(),
            one_way_cut: Vec::new(),
            restart: Vec::new(),
            primary: None,
            duplicate: 0.0,
            perception_ms: None,
            dialogue: DialoguePolicy::Random(0.5),
            notice: 0.7,
            max_time: None,
            svg: None,
            json: false,
        }
    }
}

fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("'{s}' is not MIN..MAX"))?;
    let a: f64 = a
        .trim()
        .parse()
        .map_err(|_| format!("'{a}' is not a number"))?;
    let b: f64 = b
        .trim()
        .parse()
        .map_err(|_| format!("'{b}' is not a number"))?;
    if !(a >= 0.0 && b >= a) {
        return Err(format!("range {a}..{b} must be non-negative and ordered"));
    }
    Ok((a, b))
}

fn parse_kill(s: &str) -> Result<(String, f64), String> {
    let (n, t) = s
        .split_once('@')
        .ok_or_else(|| format!("'{s}' is not NAME@SECONDS"))?;
    let t: f64 = t
        .parse()
        .map_err(|_| format!("'{t}' is not a number of seconds"))?;
    if t < 0.0 {
        return Err("kill time must be non-negative".into());
    }
    Ok((n.to_string(), t))
}

fn seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x >= 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("'{s}' is not a non-negative number of seconds")),
    }
}

fn parse_cut(s: &str) -> Result<Cut, String> {
    let (names, span) = s
        .split_once('@')
        .ok_or_else(|| format!("'{s}' is not NAME[+NAME...]@FROM..UNTIL"))?;
    let (from, until) = parse_range(span)?;
    let side: std::collections::BTreeSet<AgentId> = names
        .split('+')
        .map(str::trim)
        .filter(|n| !n.is_empty())
        .map(AgentId::new)
        .collect();
    if side.is_empty() {
        return Err(format!("'{s}' names no agent"));
    }
    Ok(Cut {
        from: Duration::from_secs_f64(from),
        until: Duration::from_secs_f64(until),
        side,
        one_way: false,
    })
}

fn parse_restart(s: &str) -> Result<Restart, String> {
    let (name, when) = s
        .split_once('@')
        .ok_or_else(|| format!("'{s}' is not NAME@SECONDS+DOWN"))?;
    let (at, down) = when
        .split_once('+')
        .ok_or_else(|| format!("'{s}' is not NAME@SECONDS+DOWN"))?;
    Ok(Restart {
        agent: AgentId::new(name.trim()),
        at: Duration::from_secs_f64(seconds(at)?),
        down: Duration::from_secs_f64(seconds(down)?),
    })
}

fn parse_dialogue(s: &str) -> Result<DialoguePolicy, String> {
    match s {
        "let-robot" | "yes" => Ok(DialoguePolicy::LetRobot),
        "keep-it" | "no" => Ok(DialoguePolicy::KeepIt),
        p => match p.parse::<f64>() {
            Ok(x) if (0.0..=1.0).contains(&x) => Ok(DialoguePolicy::Random(x)),
            _ => Err(format!(
                "'{s}' is not let-robot, keep-it or a probability 0..1"
            )),
        },
    }
}

pub fn run(a: &SimulateArgs) -> Result<ExitCode, super::CliError> {
    let node = super::load_tree(&a.tree)?;
    let tree = Arc::new(FlatTree::new(&node));
    if !(0.0..=1.0).contains(&a.loss) {
        return Err(format!("--loss {} must be within 0..1", a.loss).into());
    }
    if !(0.0..=1.0).contains(&a.duplicate) {
        return Err(format!("--duplicate {} must be within 0..1", a.duplicate).into());
    }
    if !(0.0..=1.0).contains(&a.notice) {
        return Err(format!("--notice {} must be within 0..1", a.notice).into());
    }
    let agents: Vec<(AgentId, AgentKind)> = a
        .agents
        .iter()
        .map(|n| n.trim())
        .filter(|n| !n.is_empty())
        .map(|n| {
            (
                AgentId::new(n),
                if n.starts_with("human") {
                    AgentKind::Human
                } else if n.starts_with("witness") {
                    AgentKind::Witness
                } else {
                    AgentKind::Robot
                },
            )
        })
        .collect();
    if agents.is_empty() {
        return Err("--agents names no agent".into());
    }
    let cfg = SimConfig {
        seed: a.seed,
        link: LinkConfig {
            delay_min: Duration::from_secs_f64(a.delay_ms.0 / 1e3),
            delay_max: Duration::from_secs_f64(a.delay_ms.1 / 1e3),
            loss: a.loss,
            duplicate: a.duplicate,
        },
        duration: a.durations,
        max_time: a.max_time.map(Duration::from_secs_f64),
        kills: a
            .kill
            .iter()
            .map(|(n, t)| (AgentId::new(n), Duration::from_secs_f64(*t)))
            .collect(),
        cuts: a
            .cut
            .iter()
            .cloned()
            .chain(a.one_way_cut.iter().map(|c| Cut {
                one_way: true,
                ..c.clone()
            }))
            .collect(),
        restarts: a.restart.clone(),
        primary: a.primary.as_deref().map(AgentId::new),
        perception: a.perception_ms.map(Duration::from_millis),
        dialogue: a.dialogue,
        human_notices: a.notice,
        ..SimConfig::default()
    };
    let report = simulate(&tree, &agents, &cfg).map_err(super::CliError::input)?;
    if let Some(path) = &a.svg {
        let s = svg::timing_diagram(&tree, &report.timelines, report.end);
        std::fs::write(path, s).map_err(|e| {
            super::CliError::runtime(format!("cannot write {}: {e}", path.display()))
        })?;
    }
    if a.json {
        println!("{}", to_json(&tree, &report));
    } else {
        print_readable(&tree, &report);
        if let Some(path) = &a.svg {
            println!("timing diagram: {}", path.display());
        }
    }
    Ok(if report.completed && report.violations.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn to_json(tree: &FlatTree, r: &SimReport) -> serde_json::Value {
    let exec = |outcome: Outcome| -> Vec<serde_json::Value> {
        r.executions
            .iter()
            .filter(|e| e.outcome == outcome)
            .map(|e| {
                serde_json::json!({
                    "node": tree.label(e.node),
                    "agent": e.agent.as_str(),
                    "start": round(e.start.as_secs_f64()),
                    "end": round(e.end.as_secs_f64()),
                })
            })
            .collect()
    };
    serde_json::json!({
        "tree": tree.canonical,
        "completed": r.completed,
        "time": round(r.end.as_secs_f64()),
        "behaviors": exec(Outcome::Done),
        "interrupted": r.executions.iter().filter(|e| e.outcome != Outcome::Done).map(|e| serde_json::json!({
            "node": tree.label(e.node), "agent": e.agent.as_str(), "start": round(e.start.as_secs_f64()),
            "end": round(e.end.as_secs_f64()), "outcome": e.outcome,
        })).collect::<Vec<_>>(),
        "collisions": r.collisions.iter().map(|(c, res)| serde_json::json!({
            "at": round(c.at.as_secs_f64()), "robot": c.robot.as_str(), "human": c.human.as_str(),
            "node": tree.label(c.robot_node), "human_node": tree.label(c.human_node), "resolution": format!("{res:?}"),
        })).collect::<Vec<_>>(),
        "agents": r.agents,
        "messages": {"published": r.network.0, "delivered": r.network.1, "lost": r.network.2},
        "violations": r.violations,
    })
}

fn round(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

fn print_readable(tree: &FlatTree, r: &SimReport) {
    println!("{}", tree.canonical);
    let width = r
        .agents
        .iter()
        .map(|a| a.id.as_str().len())
        .max()
        .unwrap_or(6);
    for l in &r.log {
        // Claims and withdrawals are protocol chatter; the timeline shows what people would see.
        if l.text.starts_with("claims") || l.text.starts_with("withdraws") {
            continue;
        }
        println!(
            "{:>8.2}s  {:<width$}  {}",
            l.at.as_secs_f64(),
            l.agent.as_str(),
            l.text
        );
    }
    println!();
    println!(
        "{} in {:.2} s of simulated time ({} ticks)",
        if r.completed {
            "completed"
        } else {
            "NOT completed"
        },
        r.end.as_secs_f64(),
        r.ticks
    );
    for a in &r.agents {
        let kind = match a.kind {
            AgentKind::Robot => "robot",
            AgentKind::Human => "human",
            AgentKind::Witness => "witness",
        };
        let killed = a
            .killed_at
            .map(|t| format!(", killed at {t:.2} s"))
            .unwrap_or_default();
        println!(
            "  {:<width$}  {kind}  {} behaviors, busy {:.2} s, {} messages{killed}",
            a.id.as_str(),
            a.behaviors_done,
            a.busy_s,
            a.messages_sent
        );
    }
    println!(
        "  collisions: {}; messages published {}, delivered {}, lost {}",
        r.collisions.len(),
        r.network.0,
        r.network.1,
        r.network.2
    );
    if r.violations.is_empty() {
        println!("  invariants: all hold");
    } else {
        println!("  VIOLATIONS:");
        for v in &r.violations {
            println!("    {v}");
        }
    }
}
