//! The live view of a team (`teamtree run --serve`): every agent's tree with its nodes' states,
//! the timing diagram growing as work starts and ends, the transcript and the open question of
//! a dialogue, in any browser, offline (every asset is in the binary). The page may answer the
//! open question (the same event as a spoken answer) and pause, resume or stop the run, with
//! the token printed on start; watching needs none.
//!
//! [`Feed`] is the model, fed from what agents publish; [`ViewServer`] serves it.

mod assets;
pub mod feed;
pub mod server;

/// The routes [`ViewServer::serve`] takes.
pub use axum::Router;
pub use feed::{Control, Feed, ObjectRow, Question, Recorded, RunStatus};
pub use server::ViewServer;

use std::net::SocketAddr;

/// The live view's errors.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("the live view would listen on {addr}, which is not loopback: pass --serve-remote to allow it (the page shows the lab to anyone who can reach it)")]
    NotLoopback { addr: SocketAddr },
    #[error("the live view cannot listen on {addr}: {source}")]
    Bind {
        addr: SocketAddr,
        #[source]
        source: std::io::Error,
    },
    #[error("the live view cannot start its runtime: {source}")]
    Runtime {
        #[source]
        source: std::io::Error,
    },
    #[error("the live view cannot make its token: {reason}")]
    Token { reason: String },
}
