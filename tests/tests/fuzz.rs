//! Every parser a stranger can feed (peer states and the other CDR messages, tree notation and
//! YAML, scenario and lab YAML, URDF, MCAP) on a short mutation run: every real input of its
//! corpus is accepted, mutations reach its rejections, and no input panics, gives an empty
//! error or takes over a second. The long run is `teamtree bench fuzz` (a million per parser);
//! `TEAMTREE_FUZZ_INPUTS` sets the count here.

use teamtree::fuzz::{fuzz, targets};

#[test]
fn every_parser_rejects_mutated_inputs_with_a_message_and_never_panics() {
    let n: u64 = std::env::var("TEAMTREE_FUZZ_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1500);
    let targets = targets().expect("the corpora build");
    assert_eq!(targets.len(), 7, "one target per parser");
    for t in &targets {
        let corpus = fuzz(t, 0, 1, &mut |_| {});
        assert_eq!(
            corpus.accepted,
            t.corpus.len() as u64,
            "{}: a real input of the corpus was refused",
            t.name
        );
        let r = fuzz(t, n, 7, &mut |_| {});
        println!(
            "{}: {} inputs, {} accepted, {} rejected, slowest {:.1} ms",
            r.target, r.inputs, r.accepted, r.rejected, r.slowest_ms
        );
        assert!(r.clean(), "{}: {r:#?}", t.name);
        assert!(r.rejected > 0, "{}: no mutation was rejected", t.name);
    }
}
