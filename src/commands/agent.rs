//! `teamtree agent`: run one agent as its own process, exchanging peer state over DDS.
//!
//! Self-contained on purpose (it uses only teamtree_drivers, _hal, _runtime, _tree and clap):
//! the drivers crate compiles this same file into its test binary `teamtree-drivers-agent`.

use std::collections::BTreeSet;
use std::io::Write;
use std::net::IpAddr;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use teamtree_drivers::{run_agent, DdsConfig, DdsTransport, RunnerConfig};
use teamtree_hal::WallClock;
use teamtree_runtime::{Agent, AgentConfig, AgentId};
use teamtree_tree::FlatTree;

/// Run one robot agent on wall-clock time; peers are other `teamtree agent` processes (or
/// anything that speaks teamtree_msgs/PeerState on the team topic). Behaviors are "executed" by
/// waiting a random duration (no robot yet). Exits 0 once the whole task is done.
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Keep DDS on this machine while trying it: --only-network 127.0.0.1, or run inside a \
loopback-only network namespace.\n\nExample (two terminals):\n  \
teamtree agent --name robot1 --team robot1,robot2 --tree '((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))' --only-network 127.0.0.1\n  \
teamtree agent --name robot2 --team robot1,robot2 --tree '((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))' --only-network 127.0.0.1"
)]
pub struct AgentArgs {
    /// This agent's name (unique in the team).
    #[arg(long)]
    pub name: String,
    /// The task tree: a file (notation or YAML) or notation starting with '('.
    #[arg(long)]
    pub tree: String,
    /// DDS domain id (ROS_DOMAIN_ID).
    #[arg(long, default_value_t = 0)]
    pub domain: u16,
    /// Use only the interface with this address (repeatable); 127.0.0.1 keeps DDS on this machine.
    #[arg(long = "only-network")]
    pub only_network: Vec<IpAddr>,
    /// The team roster, comma-separated (this agent is added). Without it, anyone with the
    /// same tree is a teammate and the agent listens for 1 s before its first claim.
    #[arg(long, value_delimiter = ',')]
    pub team: Vec<String>,
    /// Behavior duration range in seconds, MIN..MAX.
    #[arg(long, default_value = "1..3", value_parser = parse_range)]
    pub durations: (f64, f64),
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The ROS topic of the team (DDS name `rt/<topic>`).
    #[arg(long, default_value = teamtree_drivers::dds::DEFAULT_TOPIC)]
    pub topic: String,
    /// Give up (exit 1) after this many seconds.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Seconds to keep publishing after the task is done, so peers hear the final state.
    #[arg(long, default_value_t = 2.0)]
    pub linger: f64,
    /// DDS Security (authenticated, access-controlled, encrypted participants): a directory
    /// with identity_ca.cert.pem, cert.pem, key.pem (unencrypted), permissions_ca.cert.pem,
    /// governance.p7s and permissions.p7s, as for an SROS2 enclave. Needs a build with the
    /// `security` feature of teamtree-drivers.
    #[arg(long, value_name = "DIR")]
    pub security: Option<std::path::PathBuf>,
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
    if !(a >= 0.0 && b >= a && b.is_finite()) {
        return Err(format!("range {a}..{b} must be non-negative and ordered"));
    }
    Ok((a, b))
}

fn load_tree(arg: &str) -> Result<teamtree_tree::Node, String> {
    if arg.trim_start().starts_with('(') {
        return teamtree_tree::load(arg, "<argument>").map_err(|e| e.to_string());
    }
    let text =
        std::fs::read_to_string(arg).map_err(|e| format!("cannot read tree file {arg}: {e}"))?;
    teamtree_tree::load(&text, arg).map_err(|e| e.to_string())
}

pub fn run(args: &AgentArgs) -> Result<ExitCode, String> {
    let name = args.name.trim();
    if name.is_empty() {
        return Err("--name is empty".into());
    }
    if !(args.linger >= 0.0 && args.linger.is_finite()) {
        return Err(format!(
            "--linger {} must be a non-negative number of seconds",
            args.linger
        ));
    }
    if let Some(m) = args.max_time {
        if !(m > 0.0 && m.is_finite()) {
            return Err(format!(
                "--max-time {m} must be a positive number of seconds"
            ));
        }
    }
    let node = load_tree(&args.tree)?;
    let tree = Arc::new(FlatTree::new(&node));
    let mut cfg = AgentConfig::robot(name);
    let team: BTreeSet<AgentId> = args
        .team
        .iter()
        .map(|n| n.trim())
        .filter(|n| !n.is_empty())
        .map(AgentId::new)
        .chain([AgentId::new(name)])
        .collect();
    if !args.team.is_empty() {
        cfg.team = Some(team);
    }
    let mut agent = Agent::new(cfg, tree.clone());
    let dds = DdsConfig {
        domain_id: args.domain,
        topic: args.topic.clone(),
        node_name: name.to_string(),
        only_networks: args.only_network.clone(),
        security: args.security.clone(),
        ..DdsConfig::default()
    };
    let mut transport = DdsTransport::new(&dds).map_err(|e| e.to_string())?;
    let rc = RunnerConfig {
        durations: args.durations,
        seed: args.seed,
        linger: Duration::from_secs_f64(args.linger),
        max_time: args.max_time.map(Duration::from_secs_f64),
        ..RunnerConfig::default()
    };
    let clock = WallClock::new();
    // The clock's zero on the kernel's real-time clock, so that the lines of several agents
    // (several processes, several hosts with synchronised clocks) can be put on one time line.
    let epoch = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    let stdout = std::io::stdout();
    println!(
        "0.000 {name} up: tree {:016x} ({} behaviors), domain {}, topic rt/{}, security {}, epoch {epoch:.6}",
        tree.hash,
        tree.behaviors.len(),
        args.domain,
        args.topic.trim_start_matches('/'),
        match &args.security {
            Some(d) => d.display().to_string(),
            None => "off".into(),
        }
    );
    let report = run_agent(&mut agent, &mut transport, &clock, &rc, &mut |line| {
        let mut out = stdout.lock();
        // A closed stdout must not stop the robot: the line is lost, the run goes on.
        let _ = writeln!(out, "{line}");
        let _ = out.flush();
    })
    .map_err(|e| e.to_string())?;
    let stats = transport.stats();
    let mine = report.executed.iter().filter(|e| e.finished).count();
    println!(
        "{:.3} {name} summary: completed={} done_at={} behaviors_by_me={mine} sent={} received={} rejected={} ticks={}",
        report.end.as_secs_f64(),
        report.completed,
        report.done_at.map(|t| format!("{:.3}", t.as_secs_f64())).unwrap_or_else(|| "-".into()),
        report.messages_sent,
        report.messages_received,
        stats.rejected,
        report.ticks
    );
    Ok(if report.completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
