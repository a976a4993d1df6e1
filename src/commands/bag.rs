//! `teamtree bag`: record ROS 2 topics to MCAP, summarise a bag, play one back over DDS.
//!
//! Self-contained (teamtree_drivers and clap only).

use std::net::IpAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use teamtree_drivers::bag::dds::{play, DdsLink, PlayOptions, Recorder, TopicSpec};
use teamtree_drivers::bag::{bag_info, BagOptions, BagWriter};

use super::CliError;

/// Record, inspect and replay MCAP bags with ROS 2 schemas (readable by standard MCAP tools).
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Keep DDS on this machine while trying it: --only-network 127.0.0.1.\n\n\
Examples:\n  teamtree bag record --topics /joint_states,/teamtree/peer_state --only-network 127.0.0.1 -o run.mcap --duration 10\n  \
teamtree bag info run.mcap\n  teamtree bag play run.mcap --rate 2 --only-network 127.0.0.1"
)]
pub struct BagArgs {
    #[command(subcommand)]
    pub command: BagCommand,
}

#[derive(clap::Subcommand, Debug, Clone)]
pub enum BagCommand {
    /// Record topics until --duration passes (or the process is stopped: the file then reads
    /// up to its last second).
    Record(RecordArgs),
    /// Channels, schemas, message counts, time range and problems of a bag (recovers files
    /// without a summary).
    Info(InfoArgs),
    /// Publish a bag's messages on their topics, paced by their log times.
    Play(PlayArgs),
    /// Recorder throughput (messages/s, MB/s) writing JointStates and qHD images to a file.
    Bench(BenchArgs),
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchArgs {
    /// Scratch file (overwritten).
    #[arg(short = 'o', long, default_value = "bag-bench.mcap")]
    pub output: PathBuf,
    #[arg(long, default_value_t = 200_000)]
    pub joint_states: u64,
    #[arg(long, default_value_t = 300)]
    pub images: u64,
}

#[derive(clap::Args, Debug, Clone)]
pub struct RecordArgs {
    /// Comma-separated ROS topics, each `/name` (type from discovery) or `/name:pkg/Type`.
    #[arg(long, value_delimiter = ',', required = true)]
    pub topics: Vec<String>,
    /// DDS domain id (ROS_DOMAIN_ID).
    #[arg(long, env = "ROS_DOMAIN_ID", default_value_t = 0)]
    pub domain: u16,
    /// Use only the interface with this address (repeatable).
    #[arg(long = "only-network")]
    pub only_network: Vec<IpAddr>,
    /// Subscribe best-effort (needed to hear best-effort publishers such as cameras).
    #[arg(long)]
    pub best_effort: bool,
    /// Output file.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Stop after this many seconds.
    #[arg(long)]
    pub duration: Option<f64>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct InfoArgs {
    pub file: PathBuf,
    /// One JSON document on standard output: path, profile, channels (by id: topic, schema,
    /// encodings, messages, malformed, bytes, first/last log time in ns), messages, malformed,
    /// start, end, chunks, chunks_skipped, messages_skipped, complete, problems.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug, Clone)]
pub struct PlayArgs {
    pub file: PathBuf,
    /// Speed factor.
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    #[arg(long, env = "ROS_DOMAIN_ID", default_value_t = 0)]
    pub domain: u16,
    #[arg(long = "only-network")]
    pub only_network: Vec<IpAddr>,
    #[arg(long)]
    pub best_effort: bool,
    /// Seconds to wait for subscribers to be discovered before the first message.
    #[arg(long, default_value_t = 1.0)]
    pub lead_in: f64,
}

fn seconds(name: &str, v: f64) -> Result<Duration, String> {
    if v >= 0.0 && v.is_finite() {
        Ok(Duration::from_secs_f64(v))
    } else {
        Err(format!(
            "--{name} {v} must be a non-negative number of seconds"
        ))
    }
}

/// A failure of the machine (the disk, DDS): exit 3.
fn runtime(e: impl Into<super::Source>) -> CliError {
    CliError::runtime(e)
}

/// A driver error of `bag play`: DDS refused (the machine, 3), or the file (what was given, 2).
fn play_error(e: teamtree_drivers::DriverError) -> CliError {
    match e {
        teamtree_drivers::DriverError::Dds { .. } | teamtree_drivers::DriverError::Runtime(_) => {
            CliError::runtime(e)
        }
        other => CliError::input(other),
    }
}

pub fn run(args: &BagArgs) -> Result<ExitCode, CliError> {
    match &args.command {
        BagCommand::Bench(a) => {
            for (what, n, image) in [
                ("JointState (14 joints)", a.joint_states, None),
                ("Image 960x540 bgr8", a.images, Some((960, 540))),
            ] {
                let t = teamtree_drivers::bag::bench::writer_throughput(&a.output, n, image)
                    .map_err(runtime)?;
                println!(
                    "{what:<24} {:>8} msgs {:>8.3} s {:>12.0} msgs/s {:>9.1} MB/s  file {} B",
                    t.messages, t.seconds, t.messages_per_s, t.mb_per_s, t.file_bytes
                );
            }
            let _ = std::fs::remove_file(&a.output);
            Ok(ExitCode::SUCCESS)
        }
        BagCommand::Info(a) => {
            let info = bag_info(&a.file).map_err(CliError::input)?;
            if a.json {
                println!("{}", serde_json::to_string(&info).map_err(CliError::input)?);
            } else {
                print!("{info}");
            }
            Ok(if info.problems.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        BagCommand::Record(a) => {
            let specs = a
                .topics
                .iter()
                .map(|t| TopicSpec::parse(t))
                .collect::<Result<Vec<_>, _>>()
                .map_err(CliError::input_in("--topics"))?;
            let duration = a.duration.map(|d| seconds("duration", d)).transpose()?;
            let link = DdsLink {
                domain_id: a.domain,
                only_networks: a.only_network.clone(),
                best_effort: a.best_effort,
                ..DdsLink::default()
            };
            let mut bag = BagWriter::create(&a.output, BagOptions::default()).map_err(runtime)?;
            let mut rec = Recorder::new(&link, specs).map_err(runtime)?;
            let stop = AtomicBool::new(false);
            let start = Instant::now();
            let pb = match duration {
                Some(d) => super::progress::bar(d.as_secs().max(1), "recording"),
                None => super::progress::spinner("recording"),
            };
            let stats = rec
                .run(
                    &mut bag,
                    Duration::from_millis(2),
                    duration,
                    &stop,
                    &mut |s| {
                        pb.set_position(start.elapsed().as_secs());
                        pb.set_message(format!("{} messages, {} bytes", s.messages, s.bytes));
                        pb.tick();
                    },
                )
                .map_err(runtime)?;
            pb.finish_and_clear();
            let elapsed = start.elapsed().as_secs_f64();
            for p in rec.pending() {
                eprintln!("{}: no publisher seen, not recorded", p.name);
            }
            bag.finish().map_err(runtime)?;
            println!(
                "recorded {} messages ({} bytes, {} rejected) from {} topics in {elapsed:.1} s to {}",
                stats.messages,
                stats.bytes,
                stats.rejected,
                stats.topics.len(),
                a.output.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        BagCommand::Play(a) => {
            let link = DdsLink {
                domain_id: a.domain,
                only_networks: a.only_network.clone(),
                best_effort: a.best_effort,
                ..DdsLink::default()
            };
            let options = PlayOptions {
                rate: a.rate,
                lead_in: seconds("lead-in", a.lead_in)?,
            };
            let stop = AtomicBool::new(false);
            let pb = super::progress::bar(0, "playing");
            let stats = play(&a.file, &link, &options, &stop, &mut |done, total| {
                pb.set_length(total);
                pb.set_position(done);
            })
            .map_err(play_error)?;
            pb.finish_and_clear();
            for p in &stats.problems {
                eprintln!("{p}");
            }
            println!(
                "published {} messages, skipped {}",
                stats.published, stats.skipped
            );
            Ok(if stats.skipped == 0 {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
    }
}
