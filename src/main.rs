//! `teamtree`: robots and people working one hierarchical task as teammates.

mod commands;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use commands::CliError;

#[derive(Parser)]
#[command(
    name = "teamtree",
    version,
    about = "Robots and people working one THEN/AND/OR task tree as teammates",
    long_about = None,
    after_help = "Exit codes: 0 done; 1 the task was not completed or a check failed; 2 bad input (usage, a malformed file, an unknown name); 3 a runtime failure (a device, the network, the disk)."
)]
struct Cli {
    /// More log output (-v info, -vv debug); logs go to standard error.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and validate a task tree; print its canonical form and a summary.
    Check(commands::check::CheckArgs),
    /// Run a whole scenario on the twin (robots and simulated people), headless.
    Run(commands::run::RunArgs),
    /// Run a team on the abstract runtime (random behavior durations, no physics).
    Simulate(commands::simulate::SimulateArgs),
    /// Run one agent as its own process, exchanging peer state over DDS (ROS 2).
    Agent(commands::agent::AgentArgs),
    /// Record, inspect and replay MCAP bags with ROS 2 schemas.
    Bag(commands::bag::BagArgs),
    /// Emulate a Baxter on DDS (joint commands, joint states, grippers, faults) for tests and demos.
    BaxterEmulator(commands::baxter::BaxterEmulatorArgs),
    /// Capture demonstrations on the twin: the robot asks, a simulated person demonstrates,
    /// the robot records the order it saw the objects move (seed chapter 6.3).
    Demo(commands::demo::DemoArgs),
    /// Learn a task tree from good and bad demonstrations (seed chapter 6).
    Learn(commands::learn::LearnArgs),
    /// Choose a skill from what a person says, e.g. "I am thirsty" (seed chapter 7).
    Ask(commands::ask::AskArgs),
    /// Calibrate the table and camera frames into a frames.yaml: from observation files, or
    /// collected live on the twin or the lab's robot (touching the table, a board in view).
    Calibrate(commands::calibrate::CalibrateArgs),
    /// A real lab: `lab check LAB.yaml` prints whether its robot, cameras and calibration
    /// are ready.
    Lab(commands::lab::LabArgs),
    /// The MuJoCo twin as a robot on the network: `twin serve SCENARIO` speaks the real
    /// Baxter's ROS 2 interface with physics behind it.
    Twin(commands::twin::TwinArgs),
    /// Benchmarks: runtime tick cost, team runs, IK and trajectory timing.
    Bench(commands::bench::BenchArgs),
    /// User studies of the team task (seed chapter 5): protocol, sessions on a web page,
    /// SQLite, CSV, t-tests and correlations.
    Study(commands::study::StudyArgs),
    /// The live view in a browser, of a recorded run (`view RUN.mcap`, with a time slider)
    /// or of a team on a DDS domain now (`view --ros-domain N --tree TREE`).
    View(commands::view::ViewArgs),
}

/// Die quietly of SIGPIPE when whoever reads our output goes away (`teamtree run ... | head -1`),
/// as Unix tools do, instead of panicking in `println!` (Rust's runtime ignores SIGPIPE, so every
/// later write fails with EPIPE).
fn default_sigpipe() {
    use signal_hook::consts::SIGPIPE;
    use signal_hook::low_level::{emulate_default_handler, register};
    // SAFETY: the handler only calls emulate_default_handler, which signal-hook provides for
    // use inside signal handlers (it restores the default action and re-raises the signal).
    let r = unsafe {
        register(SIGPIPE, || {
            let _ = emulate_default_handler(SIGPIPE);
        })
    };
    if let Err(e) = r {
        eprintln!("teamtree: cannot restore the default SIGPIPE action: {e}");
    }
}

fn main() -> ExitCode {
    default_sigpipe();
    let cli = Cli::parse();
    let level = match cli.verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    let result: Result<ExitCode, CliError> = match &cli.command {
        Command::Check(a) => commands::check::run(a),
        Command::Run(a) => commands::run::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Agent(a) => commands::agent::run(a),
        Command::Bag(a) => commands::bag::run(a),
        Command::BaxterEmulator(a) => commands::baxter::run(a),
        Command::Demo(a) => commands::demo::run(a),
        Command::Learn(a) => commands::learn::run(a),
        Command::Ask(a) => commands::ask::run(a),
        Command::Lab(a) => commands::lab::run(a),
        Command::Twin(a) => commands::twin::run(a),
        Command::Calibrate(a) => commands::calibrate::calibrate(a).map(|()| ExitCode::SUCCESS),
        Command::Bench(a) => commands::bench::run(a),
        Command::View(a) => commands::view::run(a),
        Command::Study(a) => commands::study::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            let chain = e.chain();
            eprintln!("error: {}", chain[0]);
            for cause in &chain[1..] {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(e.exit_code())
        }
    }
}
