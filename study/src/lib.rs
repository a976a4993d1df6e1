//! User studies of a team task (seed chapter 5, the homophily and trust study, and studies
//! of the team task itself): the protocol as data ([`protocol`]), one participant's session
//! ([`session`]: the steps in their order of conditions, the page answers, the robot's steps
//! through a [`session::Conductor`]), one SQLite file per study ([`store`]), the
//! participant's pages ([`web`]), simulated participants ([`simulate`]), CSV export
//! ([`export`]) and the analysis ([`stats`], [`analysis`], [`report`]: the seed's Tables 5.4
//! and 5.5, Cronbach's alpha, paired t-tests, Fig. 5.3 and 5.4 as SVG).

pub mod analysis;
pub mod export;
pub mod protocol;
pub mod report;
pub mod session;
pub mod simulate;
pub mod stats;
pub mod store;
pub mod web;

pub use protocol::Study;
pub use session::Session;
pub use store::Store;

/// The study toolkit's errors.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    #[error("{source_name}: {place}: {reason}")]
    Protocol {
        source_name: String,
        place: String,
        reason: String,
    },
    #[error("cannot read or write {path}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("study file {path}")]
    Database {
        path: String,
        #[source]
        source: rusqlite::Error,
    },
    #[error("{path} was written by a newer teamtree (schema {found}; this one knows {known})")]
    Schema {
        path: String,
        found: i64,
        known: i64,
    },
    #[error("{path} is not a study file (no protocol stored)")]
    NotAStudy { path: String },
    #[error("{path} holds a study run with another protocol than {source_name}: a protocol does not change midway (use a new study file)")]
    OtherProtocol { path: String, source_name: String },
    #[error("participant code {code} is already in {path} ({steps_done} step(s) done{}): pass --resume to go on with their session, or use another code", if *finished { ", finished" } else { "" })]
    CodeUsed {
        code: String,
        path: String,
        steps_done: usize,
        finished: bool,
    },
    #[error("participant code \"{code}\": use 1 to 32 letters, digits, '-' or '_' (a code, never a name)")]
    BadCode { code: String },
    #[error("participant {code}, step {}: {}", step + 1, problems.join("; "))]
    Answers {
        code: String,
        step: usize,
        problems: Vec<String>,
    },
    #[error("analysis: {reason}")]
    Analysis { reason: String },
    #[error("a robot step failed: {what}")]
    Robot {
        what: String,
        #[source]
        source: Option<Box<dyn std::error::Error + Send + Sync>>,
    },
    #[error("cannot make the pages' token: {reason}")]
    Token { reason: String },
}
