//! `teamtree bench view`: the live view under load. A synthetic team (N agents on a tree of M
//! behaviors, each changing its state R times a second) feeds the view's server on loopback; a
//! client reads the event stream as a page does and times each agent update from the feed to
//! the client; the server's threads' CPU time is read from /proc. With `--serve` the page stays
//! up for a browser to measure its own side (tests/live_view.rs' benchmark reads the page's
//! frame and drawing times).

use super::CliError;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use teamtree_runtime::{AgentId, AgentKind, PeerMessage, Rng};
use teamtree_tree::{FlatTree, NodeId};
use teamtree_view::{Feed, ViewServer};

#[derive(clap::Args)]
pub struct BenchViewArgs {
    /// Agents sending states.
    #[arg(long, default_value_t = 8)]
    pub agents: usize,
    /// Behaviors in the tree.
    #[arg(long, default_value_t = 1000)]
    pub behaviors: usize,
    /// State changes per agent per second.
    #[arg(long, default_value_t = 10.0)]
    pub rate: f64,
    /// Seconds of load (after a 1 s warm-up).
    #[arg(long, default_value_t = 10.0)]
    pub secs: f64,
    /// Serve the page on this address and wait this many seconds before the load starts (for
    /// a browser to connect); the address is printed on standard error.
    #[arg(long, value_name = "SECS")]
    pub serve_wait: Option<f64>,
    /// One JSON document on standard output.
    #[arg(long)]
    pub json: bool,
}

/// CPU seconds (user + system) of this process' threads named `name`.
fn thread_cpu(name: &str) -> f64 {
    let ticks = 100.0; // USER_HZ on Linux
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return f64::NAN;
    };
    tasks
        .filter_map(Result::ok)
        .filter(|t| std::fs::read_to_string(t.path().join("comm")).is_ok_and(|c| c.trim() == name))
        .filter_map(|t| std::fs::read_to_string(t.path().join("stat")).ok())
        .filter_map(|stat| {
            // Fields after the command's closing parenthesis: utime is the 12th, stime the 13th.
            let rest = stat.rsplit_once(')')?.1;
            let f: Vec<&str> = rest.split_whitespace().collect();
            Some(f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?)
        })
        .sum::<f64>()
        / ticks
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Reads the event stream like a page: for each agent update, when it arrived.
fn client(
    addr: std::net::SocketAddr,
    arrivals: Arc<Mutex<Vec<(u64, Instant)>>>,
    stop: Arc<AtomicBool>,
) -> Result<(), CliError> {
    let mut c = TcpStream::connect(addr).map_err(CliError::runtime_in("connect"))?;
    c.set_read_timeout(Some(Duration::from_millis(200)))
        .map_err(CliError::runtime)?;
    write!(
        c,
        "GET /api/events HTTP/1.1\r\nHost: bench\r\nAccept: text/event-stream\r\n\r\n"
    )
    .map_err(CliError::runtime)?;
    let mut r = BufReader::new(c);
    let mut line = String::new();
    while !stop.load(Ordering::SeqCst) {
        line.clear();
        match r.read_line(&mut line) {
            Ok(0) => break,
            Ok(_) => {}
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue
            }
            Err(e) => return Err(e.to_string().into()),
        }
        let Some(data) = line.trim_end().strip_prefix("data: ") else {
            continue;
        };
        let at = Instant::now();
        let v: serde_json::Value = serde_json::from_str(data).map_err(CliError::runtime)?;
        if v["type"] == "agent" {
            // The synthetic agents put the update's number in `t` (ms).
            if let Some(n) = v["agent"]["t"].as_f64() {
                arrivals
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push((n as u64, at));
            }
        }
    }
    Ok(())
}

/// Checks the arguments (2 when wrong), then measures; what fails then is the machine (3).
pub fn run(a: &BenchViewArgs) -> Result<ExitCode, super::CliError> {
    let positive = |x: f64| x > 0.0 && x.is_finite();
    if a.agents == 0 || a.behaviors == 0 || !positive(a.rate) || !positive(a.secs) {
        return Err("--agents, --behaviors, --rate and --secs must be positive".into());
    }
    measure_all(a).map_err(CliError::runtime)
}

fn measure_all(a: &BenchViewArgs) -> Result<ExitCode, CliError> {
    let tree = Arc::new(FlatTree::new(&super::bench::bench_tree(a.behaviors)));
    let feed = Feed::new(tree.clone());
    let server = ViewServer::start(
        feed.clone(),
        "127.0.0.1:0".parse().map_err(CliError::runtime)?,
        false,
    )
    .map_err(CliError::runtime)?;
    if let Some(w) = a.serve_wait {
        eprintln!("live view: {}  token: {}", server.url(), server.token);
        std::thread::sleep(Duration::from_secs_f64(w.clamp(0.0, 600.0)));
    }
    let arrivals = Arc::new(Mutex::new(Vec::new()));
    let stop = Arc::new(AtomicBool::new(false));
    let reader = {
        let (arrivals, stop, addr) = (arrivals.clone(), stop.clone(), server.addr);
        std::thread::spawn(move || client(addr, arrivals, stop))
    };
    std::thread::sleep(Duration::from_secs(1));
    let names: Vec<AgentId> = (0..a.agents)
        .map(|i| AgentId::new(&format!("robot{i}")))
        .collect();
    let mut rng = Rng::new(1);
    let words = tree.behaviors.len().div_ceil(64);
    let mut done = vec![vec![0u64; words]; a.agents];
    let mut sent: Vec<Instant> = Vec::new();
    let period = Duration::from_secs_f64(1.0 / (a.rate * a.agents as f64));
    let cpu0 = thread_cpu("teamtree-view");
    let t0 = Instant::now();
    let mut next = t0;
    while t0.elapsed().as_secs_f64() < a.secs {
        let i = sent.len() % a.agents;
        let b = rng.below(tree.behaviors.len());
        done[i][b / 64] |= 1 << (b % 64);
        let msg = PeerMessage {
            from: names[i].clone(),
            kind: AgentKind::Robot,
            tree_hash: tree.hash,
            incarnation: 1,
            seq: sent.len() as u64 + 1,
            stamp: 0,
            seen: Vec::new(),
            claim: None,
            working: Some(NodeId(tree.behaviors[(b + 1) % tree.behaviors.len()].0)),
            done: done[i].clone(),
            skills: Vec::new(),
            grants: Vec::new(),
            plan: Vec::new(),
        };
        sent.push(Instant::now());
        // The update's number rides in the state's time (ms) for the client to match it.
        feed.peer_state(sent.len() as f64 - 1.0, &msg);
        next += period;
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = thread_cpu("teamtree-view") - cpu0;
    std::thread::sleep(Duration::from_millis(500));
    stop.store(true, Ordering::SeqCst);
    reader
        .join()
        .map_err(|_| "the reading client panicked".to_string())??;
    let arrivals = arrivals.lock().unwrap_or_else(|p| p.into_inner()).clone();
    let mut lat: Vec<f64> = arrivals
        .iter()
        .filter_map(|(n, at)| {
            sent.get(*n as usize)
                .map(|s| at.duration_since(*s).as_secs_f64() * 1e3)
        })
        .collect();
    lat.sort_by(f64::total_cmp);
    let bytes = feed.snapshot().to_string().len();
    let report = serde_json::json!({
        "agents": a.agents,
        "behaviors": tree.behaviors.len(),
        "updates_sent": sent.len(),
        "updates_received": lat.len(),
        "updates_per_s": sent.len() as f64 / wall,
        "latency_ms": { "median": percentile(&lat, 0.5), "p99": percentile(&lat, 0.99), "max": lat.last().copied().unwrap_or(f64::NAN) },
        "server_cpu_percent_of_one_core": 100.0 * cpu / wall,
        "snapshot_bytes": bytes,
    });
    if a.json {
        println!("{report}");
    } else {
        println!(
            "live view: {} agents, {} behaviors, {:.0} updates/s for {:.1} s: feed -> event stream client median {:.2} ms, p99 {:.2} ms, max {:.2} ms ({} events for {} updates: one that changes nothing sends none); server threads {:.1} % of one core; a snapshot is {} bytes",
            a.agents,
            tree.behaviors.len(),
            sent.len() as f64 / wall,
            wall,
            percentile(&lat, 0.5),
            percentile(&lat, 0.99),
            lat.last().copied().unwrap_or(f64::NAN),
            lat.len(),
            sent.len(),
            100.0 * cpu / wall,
            bytes
        );
    }
    Ok(ExitCode::SUCCESS)
}
