//! `teamtree bench peer-latency` as a stand-alone binary: it compiles the root package's
//! `src/commands/bench_peer.rs` itself, so the drivers tests and figures run exactly the code
//! behind the `teamtree` subcommand.

#[path = "../../../src/commands/bench_peer.rs"]
mod bench_peer;

use clap::Parser;

#[derive(Parser)]
#[command(
    name = "teamtree-drivers-peer-latency",
    about = "Peer-state latency between two processes over DDS (same as `teamtree bench peer-latency`)"
)]
struct Cli {
    #[command(flatten)]
    args: bench_peer::PeerLatencyArgs,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    if let Err(e) = bench_peer::check(&cli.args) {
        eprintln!("error: {e}");
        return std::process::ExitCode::from(2);
    }
    match bench_peer::run(&cli.args, &[]) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(3)
        }
    }
}
