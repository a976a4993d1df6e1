//! `teamtree baxter-emulator`: run the Baxter emulator (teamtree_drivers::emulator) as its own
//! process, speaking the robot's ROS 2 topics, until SIGINT/SIGTERM or `--duration`; then print
//! what it received as one JSON line.

use super::CliError;
use std::net::IpAddr;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use teamtree_drivers::baxter::BaxterDds;
use teamtree_drivers::emulator::{Emulator, EmulatorConfig, PeriodStats};

/// Emulate a Baxter on DDS (until --duration or Ctrl-C, then a JSON report) as the robot behaves: joint commands in, joint states out at 100 Hz
/// (and a finger-only publisher) within the URDF limits at the speed ratio, grippers that need
/// calibrating and acknowledge commands by sender and sequence, /robot/state with the e-stop
/// cycle, and the persistent settings (speed ratio, command timeout, joint-state rate).
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Keep DDS on this machine while trying it: --only-network 127.0.0.1, or run inside a \
loopback-only network namespace.\n\nExample:\n  \
teamtree baxter-emulator --only-network 127.0.0.1 --enabled --estop-after 10"
)]
pub struct BaxterEmulatorArgs {
    /// DDS domain id (ROS_DOMAIN_ID).
    #[arg(long, env = "ROS_DOMAIN_ID", default_value_t = 0)]
    pub domain: u16,
    /// Use only the interface with this address (repeatable); 127.0.0.1 keeps DDS on this machine.
    #[arg(long = "only-network")]
    pub only_network: Vec<IpAddr>,
    /// Start with the motors enabled (otherwise /robot/set_super_enable enables them).
    #[arg(long)]
    pub enabled: bool,
    /// Joint integration and joint-state rate (Hz).
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Every grip misses (closes to 0 with `missed` set).
    #[arg(long)]
    pub gripper_miss: bool,
    /// Start with the grippers calibrated (a robot just powered on has them uncalibrated, and
    /// they ignore motion commands until a driver calibrates them).
    #[arg(long)]
    pub grippers_calibrated: bool,
    /// The speed ratio the last user left (the robot's default 0.3); a driver sets its own.
    #[arg(long, default_value_t = 0.3)]
    pub speed_ratio: f64,
    /// Assert the e-stop this many seconds after start.
    #[arg(long, value_name = "SECS")]
    pub estop_after: Option<f64>,
    /// Stop publishing joint states this many seconds after start.
    #[arg(long, value_name = "SECS")]
    pub stall_joint_states_after: Option<f64>,
    /// Exit after this many seconds (default: until SIGINT or SIGTERM).
    #[arg(long, value_name = "SECS")]
    pub duration: Option<f64>,
}

fn secs(flag: &str, v: Option<f64>) -> Result<Option<Duration>, CliError> {
    match v {
        None => Ok(None),
        Some(s) if s.is_finite() && s >= 0.0 => Ok(Some(Duration::from_secs_f64(s))),
        Some(s) => Err(format!("--{flag} {s}: expected a non-negative number of seconds").into()),
    }
}

pub fn run(a: &BaxterEmulatorArgs) -> Result<ExitCode, super::CliError> {
    if !(a.rate.is_finite() && a.rate > 0.0 && a.rate <= 1000.0) {
        return Err(format!("--rate {}: expected a rate in (0, 1000] Hz", a.rate).into());
    }
    let duration = secs("duration", a.duration)?;
    let cfg = EmulatorConfig {
        dds: BaxterDds {
            domain_id: a.domain,
            only_networks: a.only_network.clone(),
        },
        rate_hz: a.rate,
        enabled: a.enabled,
        gripper_miss: a.gripper_miss,
        grippers_calibrated: a.grippers_calibrated,
        speed_ratio: a.speed_ratio,
        estop_after: secs("estop-after", a.estop_after)?,
        stall_joint_states_after: secs("stall-joint-states-after", a.stall_joint_states_after)?,
        ..EmulatorConfig::default()
    };
    // The settings are checked: what fails now is DDS.
    let emu = Emulator::spawn(cfg).map_err(CliError::runtime)?;
    eprintln!(
        "baxter-emulator: domain {}, {} Hz{}",
        a.domain,
        a.rate,
        if a.enabled { ", enabled" } else { "" }
    );
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, stop.clone())
            .map_err(CliError::runtime_in(format!("cannot handle signal {sig}")))?;
    }
    let start = Instant::now();
    let stats = std::thread::scope(|s| {
        let stop = stop.as_ref();
        if let Some(d) = duration {
            s.spawn(move || {
                while start.elapsed() < d && !stop.load(Ordering::SeqCst) {
                    std::thread::sleep(Duration::from_millis(20));
                }
                stop.store(true, Ordering::SeqCst);
            });
        }
        let r = emu.run_until(stop);
        stop.store(true, Ordering::SeqCst);
        r
    })
    .map_err(CliError::runtime)?;
    let limb = |i: usize| {
        let l = &stats.limbs[i];
        let p = PeriodStats::of(&l.periods_ns);
        serde_json::json!({
            "commands": l.commands,
            "applied": l.applied,
            "out_of_limits": l.out_of_limits,
            "ignored": l.ignored,
            "period_median_ms": p.map(|p| p.median.as_secs_f64() * 1e3),
            "period_p99_ms": p.map(|p| p.p99.as_secs_f64() * 1e3),
        })
    };
    println!(
        "{}",
        serde_json::json!({
            "left": limb(0),
            "right": limb(1),
            "enable_requests": stats.enable_requests,
            "gripper_commands": [stats.grippers[0].handled.len(), stats.grippers[1].handled.len()],
            "joint_states_published": stats.joint_states_published,
            "publish_dropped": stats.publish_dropped,
            "rejected": stats.rejected,
        })
    );
    Ok(ExitCode::SUCCESS)
}
