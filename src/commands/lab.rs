//! `teamtree lab check LAB.yaml`: the readiness table of a lab (see [`teamtree::lab`]).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use teamtree::lab::{check, LabConfig};

/// The lab: its configuration file and whether it is ready.
#[derive(clap::Args, Debug)]
pub struct LabArgs {
    #[command(subcommand)]
    pub what: LabWhat,
}

#[derive(clap::Subcommand, Debug)]
pub enum LabWhat {
    /// Connect to the robot and cameras of LAB.yaml as an observer (nothing is commanded),
    /// listen, and print a readiness table: each topic seen and at what rate, the robot
    /// enabled and its e-stop state, the grippers calibrated, the calibration frames present.
    /// Exit 0 only when every row is ok, 1 when one is not, 2 for a bad lab file.
    #[command(
        after_help = "Example:\n  teamtree lab check lab.yaml --listen 3\n\nSee docs/deploy-baxter.md for what each row means at each step of a deployment."
    )]
    Check {
        /// The lab file (robot domain and interfaces, cameras, frames file, objects, people).
        lab: PathBuf,
        /// Seconds to listen before judging rates.
        #[arg(long, default_value_t = 2.0)]
        listen: f64,
        /// Print the table as JSON.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(a: &LabArgs) -> Result<ExitCode, super::CliError> {
    match &a.what {
        LabWhat::Check { lab, listen, json } => {
            if !(listen.is_finite() && *listen > 0.0 && *listen <= 600.0) {
                return Err(format!("--listen {listen}: expected 0 < seconds <= 600").into());
            }
            let cfg = LabConfig::load(lab).map_err(super::CliError::input)?;
            let only = if cfg.robot.only_network.is_empty() {
                "all interfaces".to_string()
            } else {
                cfg.robot
                    .only_network
                    .iter()
                    .map(|a| a.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            if !json {
                eprintln!(
                    "lab {}: {} on DDS domain {} ({only}); listening {listen:.1} s ...",
                    lab.display(),
                    cfg.robot.kind,
                    cfg.robot.domain
                );
            }
            // The lab file is read; what fails now is the robot's network or DDS.
            let r =
                check(&cfg, Duration::from_secs_f64(*listen)).map_err(super::CliError::runtime)?;
            if *json {
                println!("{}", serde_json::json!({ "ready": r.ready(), "report": r }));
            } else {
                print!("{}", r.table());
            }
            Ok(if r.ready() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
    }
}
