//! Skill selection with the real model (all-MiniLM-L6-v2, installed by scripts/setup) on the
//! held-out requests (planner/semantic/tests/data/). The first set was written before any
//! tuning and measured once (seed 34/72, embedding 63/72, fused 60/72), then tuned on; the
//! second was written before that tuning and measured once after it. The floors keep the
//! figures where they were measured.

use std::path::PathBuf;
use std::sync::OnceLock;

use teamtree_embed::requests::{answer_all, load_requests};
use teamtree_embed::{locate, MiniLm};
use teamtree_semantic::{
    choose, MemoryConfig, Method, Selection, SemanticError, SemanticMemory, SkillIndex, SkillSet,
};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn model() -> &'static MiniLm {
    static M: OnceLock<MiniLm> = OnceLock::new();
    M.get_or_init(|| {
        let dir = match locate(None) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        match MiniLm::load(&dir) {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        }
    })
}

fn memory() -> &'static SemanticMemory {
    static M: OnceLock<SemanticMemory> = OnceLock::new();
    M.get_or_init(|| match SemanticMemory::load(&MemoryConfig::default()) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    })
}

fn skills(file: &str) -> SkillSet {
    match SkillSet::load(&root().join("examples").join(file)) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// Requests right by the seed's method, the embedding and the fused score, out of `file`'s.
fn right_of(file: &str, count: usize) -> (usize, usize, usize) {
    let set = skills("skills-home.yaml");
    let index = match SkillIndex::new(&set, model()) {
        Ok(i) => i,
        Err(e) => panic!("{e}"),
    };
    let requests = match load_requests(&root().join("planner/semantic/tests/data").join(file)) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(requests.len(), count);
    let right = |method| match answer_all(memory(), &set, model(), &index, method, &requests) {
        Ok(a) => a.iter().filter(|a| a.correct()).count(),
        Err(e) => panic!("{e}"),
    };
    (
        right(Method::Seed),
        right(Method::Embedding),
        right(Method::Fused),
    )
}

#[test]
fn the_embedding_methods_beat_the_seeds_on_requests_nobody_tuned_for() {
    // The third held-out set, measured once (margin 0.02): seed 40/72, embedding 68/72, fused
    // 68/72.
    let (seed, embedding, fused) = right_of("heldout_requests_v3.yaml", 72);
    assert!(embedding >= 65, "embedding {embedding}/72");
    assert!(fused >= 65, "fused {fused}/72");
    assert!(seed < fused, "seed {seed}, fused {fused}");
    // The second, measured once: seed 33/72, embedding 62/72, fused 59/72; now tuned on (the
    // larger commonsense table, the margin): seed 41/72, fused 63/72.
    let (seed, embedding, fused) = right_of("heldout_requests_v2.yaml", 72);
    assert!(embedding >= 60, "embedding {embedding}/72");
    assert!(fused >= 57, "fused {fused}/72");
    assert!(seed < fused, "seed {seed}, fused {fused}");
    // The first set, now tuned on (the skills' later examples, the fused margin): seed 34,
    // embedding 68, fused 69 of 72.
    let (seed, embedding, fused) = right_of("heldout_requests.yaml", 72);
    assert!(embedding >= 66, "embedding {embedding}/72");
    assert!(fused >= 67, "fused {fused}/72");
    assert!(seed < fused, "seed {seed}, fused {fused}");
}

#[test]
fn a_request_no_skill_fits_is_answered_as_such() {
    let set = skills("skills-kitchen.yaml");
    let index = match SkillIndex::new(&set, model()) {
        Ok(i) => i,
        Err(e) => panic!("{e}"),
    };
    let objects = set.objects();
    let sel = Selection::with_embedding(Method::Fused, model(), &index);
    for request in ["I am cold", "Turn on the lights"] {
        match choose(memory(), &set, request, &objects, &sel) {
            Err(SemanticError::NoSkillFits {
                score, threshold, ..
            }) => {
                assert!(score < threshold)
            }
            other => panic!("{request}: {:?}", other.map(|c| c.skill)),
        }
    }
    let chosen = match choose(memory(), &set, "I would like a coffee", &objects, &sel) {
        Ok(c) => set.skills[c.skill].name.clone(),
        Err(e) => panic!("{e}"),
    };
    assert_eq!(chosen, "coffee making");
}

#[test]
fn similar_requests_are_near_and_unrelated_ones_far() {
    let v = |t: &str| match model().embed_text(t) {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    };
    let near = teamtree_semantic::cosine(&v("I am thirsty"), &v("I would like something to drink"));
    let far = teamtree_semantic::cosine(&v("I am thirsty"), &v("wipe the table"));
    assert!(near > 0.4 && far < 0.25, "near {near}, far {far}");
    let unit: f32 = v("tea").iter().map(|x| x * x).sum();
    assert!((unit - 1.0).abs() < 1e-4, "unit length: {unit}");
}

/// With a clear embedding choice the seed's score stays out of the fused one: muesli was taken
/// as salad making when the seed's score counted for every skill (the first held-out set's
/// run); within the margin it only breaks near-ties.
#[test]
fn the_seed_score_only_breaks_near_ties_of_the_embedding() {
    use teamtree_embed::requests::{answer_with, Request};
    let set = skills("skills-home.yaml");
    let index = match SkillIndex::new(&set, model()) {
        Ok(i) => i,
        Err(e) => panic!("{e}"),
    };
    let got = |say: &str, margin: f32| {
        let mut sel = Selection::with_embedding(Method::Fused, model(), &index);
        sel.fuse_margin = margin;
        let one = [Request {
            say: say.into(),
            skill: String::new(),
        }];
        match answer_with(memory(), &set, &sel, &one) {
            Ok(a) => a[0].got.clone(),
            Err(e) => panic!("{e}"),
        }
    };
    let muesli = "Pour me a bowl of muesli";
    // The embedding alone (no skill within a negative margin) picks cereal, and so does the
    // fused score; with the seed's score on every skill, salad's lettuce and bowl win.
    assert_eq!(got(muesli, -1.0), "cereal breakfast");
    assert_eq!(
        got(muesli, teamtree_semantic::FUSE_MARGIN),
        "cereal breakfast"
    );
    assert_eq!(got(muesli, f32::INFINITY), "salad making");
}
