//! The runtime says what it decides in its logs: `RUST_LOG=teamtree_runtime=debug` shows every
//! agent's claims, starts, finishes and the grants it gives; `trace` adds every message heard
//! with what it acknowledges.

use std::io::Write;
use std::sync::{Arc, Mutex};

use teamtree_runtime::{simulate, AgentId, AgentKind, SimConfig};
use teamtree_tree::{parse, FlatTree};

#[derive(Clone, Default)]
struct Captured(Arc<Mutex<Vec<u8>>>);

impl Write for Captured {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn logs_of(level: &str) -> String {
    let out = Captured::default();
    let writer = out.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::new(format!(
            "teamtree_runtime={level}"
        )))
        .with_writer(move || writer.clone())
        .with_ansi(false)
        .finish();
    let tree = Arc::new(FlatTree::new(
        &parse("((PLACE cup)THEN(PLACE tea))").expect("tree"),
    ));
    let agents = [
        (AgentId::new("robot1"), AgentKind::Robot),
        (AgentId::new("robot2"), AgentKind::Robot),
    ];
    tracing::subscriber::with_default(subscriber, || {
        let r = simulate(&tree, &agents, &SimConfig::default()).expect("team");
        assert!(r.completed);
    });
    let bytes = out.0.lock().unwrap_or_else(|p| p.into_inner()).clone();
    String::from_utf8_lossy(&bytes).into_owned()
}

#[test]
fn debug_logs_tell_claims_starts_finishes_and_grants() {
    let log = logs_of("debug");
    for what in [
        "Claimed",
        "Started",
        "Finished",
        "grants [",
        "agent=robot1",
        "agent=robot2",
    ] {
        assert!(log.contains(what), "no '{what}' in the debug log:\n{log}");
    }
    assert!(
        !log.contains("acknowledges"),
        "messages heard are trace, not debug"
    );
    let trace = logs_of("trace");
    assert!(trace.contains("acknowledges"), "{trace}");
}
