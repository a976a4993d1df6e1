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
pub mod study;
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

/// An error as it came, with what caused it (`source()`), kept up to main.
pub type Source = Box<dyn std::error::Error + Send + Sync>;

/// Why a command failed, for its exit code: the input (usage, a malformed file, an unknown
/// name: 2) or the machine (a device, the network, the disk: 3). A message alone is bad input.
/// The error keeps its sources; [`CliError::chain`] is what main prints.
#[derive(Debug)]
#[non_exhaustive]
pub enum CliError {
    Input(Source),
    Runtime(Source),
}

impl CliError {
    /// What the user gave is wrong.
    pub fn input(e: impl Into<Source>) -> CliError {
        CliError::Input(e.into())
    }

    /// A failure of the machine (device, network, disk), not of what the user gave.
    pub fn runtime(e: impl Into<Source>) -> CliError {
        CliError::Runtime(e.into())
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Runtime(_) => 3,
        }
    }

    fn inner(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
        match self {
            CliError::Input(e) | CliError::Runtime(e) => e.as_ref(),
        }
    }

    /// The error, then each error that caused it, outermost first; a cause whose text the
    /// message before it already says is left out.
    pub fn chain(&self) -> Vec<String> {
        let mut out = vec![self.inner().to_string()];
        let mut next = self.inner().source();
        while let Some(e) = next {
            let text = e.to_string();
            if !out.last().is_some_and(|prev| prev.contains(&text)) {
                out.push(text);
            }
            next = e.source();
        }
        out
    }
}

impl From<String> for CliError {
    fn from(s: String) -> CliError {
        CliError::Input(s.into())
    }
}

impl From<&str> for CliError {
    fn from(s: &str) -> CliError {
        CliError::Input(s.into())
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.inner())
    }
}

/// A run's error, by whose it is: the scenario and the files it names are input; the twin,
/// a device, the network and the recording are the machine.
pub fn run_error(e: teamtree::run::RunError) -> CliError {
    use teamtree::run::RunError;
    match e {
        RunError::Scenario { .. } | RunError::Io { .. } | RunError::NotAvailable { .. } => {
            CliError::input(e)
        }
        RunError::Twin(_)
        | RunError::Device { .. }
        | RunError::Network(_)
        | RunError::Record(_) => CliError::runtime(e),
    }
}

/// The live view's error: an address refused by the rules is input, a failed bind the machine.
pub fn view_error(e: teamtree_view::ViewError) -> CliError {
    match e {
        teamtree_view::ViewError::NotLoopback { .. } => CliError::input(e),
        _ => CliError::runtime(e),
    }
}

#[cfg(test)]
mod cli_error_tests {
    use super::CliError;

    /// An error whose message does not repeat its cause, as the chain wants them.
    #[derive(Debug)]
    struct Writing(std::io::Error);

    impl std::fmt::Display for Writing {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("cannot write the frames file")
        }
    }

    impl std::error::Error for Writing {
        fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
            Some(&self.0)
        }
    }

    #[test]
    fn the_chain_keeps_each_cause_once_and_the_code_says_whose() {
        let io = || std::io::Error::new(std::io::ErrorKind::NotFound, "no such folder");
        let e = CliError::runtime(Writing(io()));
        assert_eq!(
            e.chain(),
            ["cannot write the frames file", "no such folder"]
        );
        assert_eq!(e.exit_code(), 3);
        // A message that already says its cause shows it once.
        let said = teamtree_semantic::SemanticError::Write {
            path: "skills.yaml".into(),
            source: io(),
        };
        let e = CliError::runtime(said);
        assert_eq!(e.chain(), ["cannot write skills.yaml: no such folder"]);
        let e = CliError::from("--loss 2 must be within 0..1");
        assert_eq!(e.chain(), ["--loss 2 must be within 0..1"]);
        assert_eq!(e.exit_code(), 2);
    }
}
