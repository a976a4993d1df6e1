//! `teamtree agent` as a stand-alone binary, for the multi-process DDS test in `tests/dds.rs`.
//! It compiles the root package's `src/commands/agent.rs` itself, so the test runs exactly the
//! code behind `teamtree agent`.

#[path = "../../../src/commands/agent.rs"]
mod agent;

use clap::Parser;

#[derive(Parser)]
#[command(
    name = "teamtree-drivers-agent",
    about = "One teamtree agent over DDS (same as `teamtree agent`)"
)]
struct Cli {
    #[command(flatten)]
    args: agent::AgentArgs,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match agent::run(&cli.args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}
