//! `teamtree bench peer-latency`: peer-state latency between two processes over DDS.
//!
//! Self-contained on purpose (it uses only teamtree_drivers, serde_json and clap): the drivers
//! crate compiles this same file into its binary `teamtree-drivers-peer-latency`. The command
//! starts this same executable twice, as a receiver and a publisher (`--role`), and prints the
//! receiver's figures.

use std::io::{BufRead, BufReader, Write};
use std::net::IpAddr;
use std::process::{Command, ExitCode, Stdio};
use std::time::Duration;

use teamtree_drivers::dds::{DdsConfig, DEFAULT_TOPIC};
use teamtree_drivers::latency::{self, LatencyConfig, LatencyReport};

/// Two processes, one publishing time-stamped teamtree_msgs/PeerState at a fixed rate on the
/// team topic (reliable, transient-local, keep-last 10), the other measuring one-way latency on
/// the shared kernel clock. Prints median, p99, max and losses.
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Keeps DDS on 127.0.0.1 by default; run it inside a loopback-only network namespace \
(shared/scripts/netns-run) to be sure nothing leaves the machine."
)]
pub struct PeerLatencyArgs {
    /// Measured samples.
    #[arg(long, default_value_t = 1000)]
    pub count: u64,
    /// Samples per second.
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Seconds of warm-up (discovery, matching) before the first measured sample.
    #[arg(long, default_value_t = 2.0)]
    pub warmup: f64,
    #[arg(long, default_value_t = 77)]
    pub domain: u16,
    /// Interfaces DDS may use (repeatable).
    #[arg(long = "only-network", default_value = "127.0.0.1")]
    pub only_network: Vec<IpAddr>,
    /// Print the figures as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Internal: run one side only (publish or receive).
    #[arg(long, hide = true)]
    pub role: Option<String>,
}

/// Why a run failed: the error as it came (DDS, a process, a report that does not parse).
pub type Failure = Box<dyn std::error::Error + Send + Sync>;

/// What the benchmark was doing when a process or pipe failed; the error is its source.
#[derive(Debug, thiserror::Error)]
#[error("{what}")]
pub struct Step {
    what: &'static str,
    #[source]
    source: std::io::Error,
}

fn step(what: &'static str) -> impl FnOnce(std::io::Error) -> Step {
    move |source| Step { what, source }
}

fn config(args: &PeerLatencyArgs) -> Result<LatencyConfig, String> {
    if !(args.warmup >= 0.0 && args.warmup.is_finite()) {
        return Err(format!("--warmup {} must be non-negative", args.warmup));
    }
    Ok(LatencyConfig {
        dds: DdsConfig {
            domain_id: args.domain,
            topic: DEFAULT_TOPIC.into(),
            only_networks: args.only_network.clone(),
            ..DdsConfig::default()
        },
        count: args.count,
        rate_hz: args.rate,
        warmup: Duration::from_secs_f64(args.warmup),
        ..LatencyConfig::default()
    })
}

/// What is wrong with the arguments, before anything starts (a failure after this is the
/// machine's: DDS, processes).
pub fn check(args: &PeerLatencyArgs) -> Result<(), String> {
    config(args)?;
    match args.role.as_deref() {
        None | Some("publish") | Some("receive") => Ok(()),
        Some(other) => Err(format!("--role {other}: expected publish or receive")),
    }
}

/// Run the benchmark. `subcommand` is how this executable is told to run it again (e.g.
/// `["bench", "peer-latency"]` for `teamtree`, nothing for the drivers' binary).
pub fn run(args: &PeerLatencyArgs, subcommand: &[&str]) -> Result<ExitCode, Failure> {
    let cfg = config(args)?;
    match args.role.as_deref() {
        Some("publish") => {
            let sent = latency::publish(&cfg)?;
            println!("sent {sent}");
            return Ok(ExitCode::SUCCESS);
        }
        Some("receive") => {
            let report = latency::receive(&cfg, &mut || {
                println!("ready");
                let _ = std::io::stdout().flush();
            })?;
            let json = serde_json::to_string(&report)?;
            println!("report {json}");
            return Ok(ExitCode::SUCCESS);
        }
        Some(other) => return Err(format!("--role {other}: expected publish or receive").into()),
        None => {}
    }
    let exe = std::env::current_exe().map_err(step("own executable"))?;
    let side = |role: &str| {
        let mut c = Command::new(&exe);
        c.args(subcommand)
            .args(["--role", role])
            .args(["--count", &args.count.to_string()])
            .args(["--rate", &args.rate.to_string()])
            .args(["--warmup", &args.warmup.to_string()])
            .args(["--domain", &args.domain.to_string()]);
        for n in &args.only_network {
            c.args(["--only-network", &n.to_string()]);
        }
        c.stdout(Stdio::piped()).stderr(Stdio::inherit());
        c
    };
    let mut receiver = side("receive")
        .spawn()
        .map_err(step("starting the receiver"))?;
    let out = receiver.stdout.take().ok_or("the receiver has no stdout")?;
    let mut lines = BufReader::new(out).lines();
    match lines.next() {
        Some(Ok(l)) if l == "ready" => {}
        other => {
            let _ = receiver.kill();
            return Err(format!("the receiver did not get ready: {other:?}").into());
        }
    }
    let publisher = side("publish")
        .spawn()
        .map_err(step("starting the publisher"))?;
    let pub_out = publisher
        .wait_with_output()
        .map_err(step("waiting for the publisher"))?;
    let report: Option<LatencyReport> = lines
        .map_while(Result::ok)
        .filter_map(|l| l.strip_prefix("report ").map(str::to_string))
        .find_map(|j| serde_json::from_str(&j).ok());
    let rstatus = receiver.wait().map_err(step("waiting for the receiver"))?;
    if !pub_out.status.success() || !rstatus.success() {
        return Err(format!(
            "publisher exited {:?}, receiver {:?}",
            pub_out.status.code(),
            rstatus.code()
        )
        .into());
    }
    let report = report.ok_or("the receiver printed no report")?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "peer-state latency, 2 processes, {} samples at {} Hz: received {} (dup {}, reordered {}), median {:.0} µs, p99 {:.0} µs, max {:.0} µs, mean {:.0} µs",
            report.expected,
            args.rate,
            report.received,
            report.duplicates,
            report.reordered,
            report.median_us,
            report.p99_us,
            report.max_us,
            report.mean_us
        );
    }
    Ok(ExitCode::SUCCESS)
}
