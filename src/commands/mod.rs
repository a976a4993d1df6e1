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
pub fn load_tree(arg: &str) -> Result<teamtree_tree::Node, CliError> {
    let path = std::path::Path::new(arg);
    if arg.trim_start().starts_with('(') {
        teamtree_tree::load(arg, "<argument>").map_err(CliError::input)
    } else if path.exists() {
        let text = std::fs::read_to_string(path)
            .map_err(CliError::input_in(format!("cannot read {arg}")))?;
        teamtree_tree::load(&text, arg).map_err(CliError::input)
    } else {
        Err(
            format!("'{arg}' is neither a file nor a tree in notation (a tree starts with '(')")
                .into(),
        )
    }
}

/// An error as it came, with what caused it (`source()`), kept up to main.
pub type Source = Box<dyn std::error::Error + Send + Sync>;

/// What a command was doing when an error came; the error is its source.
#[derive(Debug, thiserror::Error)]
#[error("{what}")]
pub struct Doing {
    what: String,
    #[source]
    source: Source,
}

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

    /// Bad input found while doing `what`, for `map_err`: the error stays its source.
    pub fn input_in<E: Into<Source>>(what: impl Into<String>) -> impl FnOnce(E) -> CliError {
        let what = what.into();
        move |e| {
            CliError::input(Doing {
                what,
                source: e.into(),
            })
        }
    }

    /// A failure of the machine while doing `what`, for `map_err`: the error stays its source.
    pub fn runtime_in<E: Into<Source>>(what: impl Into<String>) -> impl FnOnce(E) -> CliError {
        let what = what.into();
        move |e| {
            CliError::runtime(Doing {
                what,
                source: e.into(),
            })
        }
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

/// A command's error says what its inner error says, so its causes are the inner one's.
impl std::error::Error for CliError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.inner().source()
    }
}

/// Whose each error of the library's modules is: the machine's unless it says it is the input's.
macro_rules! by_kind {
    ($($t:ty => $input:expr),* $(,)?) => {$(
        impl From<$t> for CliError {
            fn from(e: $t) -> CliError {
                let is_input: fn(&$t) -> bool = $input;
                if is_input(&e) {
                    CliError::input(e)
                } else {
                    CliError::runtime(e)
                }
            }
        }
    )*};
}

by_kind! {
    teamtree::calibrate::CalibrateError => |e| e.is_input(),
    teamtree::twin::ServeError => |e| e.is_input(),
    teamtree::lab::DeviceError => |_| false,
    teamtree::lab::LabError => |e| !matches!(e, teamtree::lab::LabError::World(_)),
    teamtree::run::RunError => |e| e.is_input(),
    // An address the rules refuse is input; a failed bind is the machine's.
    teamtree_view::ViewError => |e| matches!(e, teamtree_view::ViewError::NotLoopback { .. }),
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

    /// The library's errors reach main whole: what they were doing, then the driver's,
    /// the solver's or the file's error as its cause; the exit code from the kind.
    #[test]
    fn library_errors_keep_their_cause_and_say_whose_they_are() {
        use teamtree::calibrate::CalibrateError;
        use teamtree::lab::DeviceError;
        let timeout = teamtree_hal::HalError::Timeout {
            what: "the robot's state".into(),
            after: std::time::Duration::from_secs(20),
        };
        let e = CliError::from(DeviceError::NotReady {
            device: "Baxter".into(),
            source: timeout.clone(),
        });
        assert_eq!(e.exit_code(), 3);
        assert_eq!(e.chain(), ["Baxter", &timeout.to_string()]);
        // Through the calibration the device's error keeps both causes.
        let e = CliError::from(CalibrateError::from(DeviceError::NotReady {
            device: "Baxter".into(),
            source: timeout.clone(),
        }));
        assert_eq!((e.exit_code(), e.chain().len()), (3, 2));
        let e = CliError::from(CalibrateError::Rig("no camera 'kinect2'".into()));
        assert_eq!(
            (e.exit_code(), e.chain()),
            (2, vec!["no camera 'kinect2'".to_string()])
        );
        let missing = teamtree_kinematics::FrameTree::new("base")
            .transform("kinect", "table")
            .expect_err("an empty tree has no kinect");
        let e = CliError::from(CalibrateError::frames(
            "frames.yaml: no calibration of 'kinect'",
        )(missing.clone()));
        assert_eq!(e.exit_code(), 2);
        assert_eq!(
            e.chain(),
            [
                "frames.yaml: no calibration of 'kinect'",
                &missing.to_string()
            ]
        );
        let write = teamtree::twin::ServeError::write(std::path::Path::new("/nope/world.yaml"))(
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such folder"),
        );
        let e = CliError::from(write);
        assert_eq!(e.exit_code(), 3);
        assert_eq!(e.chain(), ["/nope/world.yaml", "no such folder"]);
    }
}
