//! One file per subcommand. Each `run` returns the exit code, or a [`CliError`]: bad input
//! (exit 2) or a runtime failure (exit 3).

pub mod agent;
pub mod ask;
pub mod bag;
pub mod baxter;
pub mod bench;
pub mod bench_peer;
pub mod bench_render;
pub mod bench_scenarios;
pub mod bench_view;
pub mod calibrate;
pub mod check;
pub mod demo;
pub mod kinematics;
pub mod lab;
pub mod learn;
pub mod perceive;
pub mod progress;
pub mod run;
pub mod simulate;
pub mod twin;
pub mod view;

/// Read a tree given as notation on the command line or as a file (notation or YAML).
pub fn load_tree(arg: &str) -> Result<teamtree_tree::Node, String> {
    let path = std::path::Path::new(arg);
    if !arg.trim_start().starts_with('(') && path.exists() {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {arg}: {e}"))?;
        teamtree_tree::load(&text, arg).map_err(|e| e.to_string())
    } else if arg.trim_start().starts_with('(') {
        teamtree_tree::load(arg, "<argument>").map_err(|e| e.to_string())
    } else {
        Err(format!(
            "'{arg}' is neither a file nor a tree in notation (a tree starts with '(')"
        ))
    }
}

/// Why a command failed, for its exit code: the input (usage, a malformed file, an unknown
/// name: 2) or the machine (a device, the network, the disk: 3). A message alone is bad input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CliError {
    Input(String),
    Runtime(String),
}

impl CliError {
    /// A failure of the machine (device, network, disk), not of what the user gave.
    pub fn runtime(e: impl std::fmt::Display) -> CliError {
        CliError::Runtime(e.to_string())
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Runtime(_) => 3,
        }
    }
}

impl From<String> for CliError {
    fn from(s: String) -> CliError {
        CliError::Input(s)
    }
}

impl From<&str> for CliError {
    fn from(s: &str) -> CliError {
        CliError::Input(s.to_string())
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CliError::Input(s) | CliError::Runtime(s) => f.write_str(s),
        }
    }
}

/// A run's error, by whose it is: the scenario and the files it names are input; the twin,
/// a device, the network and the recording are the machine.
pub fn run_error(e: teamtree::run::RunError) -> CliError {
    use teamtree::run::RunError;
    match e {
        RunError::Scenario { .. } | RunError::Io { .. } | RunError::NotAvailable { .. } => {
            CliError::Input(e.to_string())
        }
        RunError::Twin(_)
        | RunError::Device { .. }
        | RunError::Network(_)
        | RunError::Record(_) => CliError::Runtime(e.to_string()),
    }
}

/// The live view's error: an address refused by the rules is input, a failed bind the machine.
pub fn view_error(e: teamtree_view::ViewError) -> CliError {
    match e {
        teamtree_view::ViewError::NotLoopback { .. } => CliError::Input(e.to_string()),
        _ => CliError::Runtime(e.to_string()),
    }
}
