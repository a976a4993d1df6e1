//! Skill selection with the real model (all-MiniLM-L6-v2, installed by scripts/setup) on the
//! held-out requests, written before any tuning (planner/semantic/tests/data/). Measured on
//! the first run: seed 34/72, embedding 63/72, fused 60/72; these floors keep them there.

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

#[test]
fn the_embedding_methods_beat_the_seeds_on_requests_nobody_tuned_for() {
    let set = skills("skills-home.yaml");
    let index = match SkillIndex::new(&set, model()) {
        Ok(i) => i,
        Err(e) => panic!("{e}"),
    };
    let requests =
        match load_requests(&root().join("planner/semantic/tests/data/heldout_requests.yaml")) {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        };
    assert_eq!(requests.len(), 72);
    let right = |method| match answer_all(memory(), &set, model(), &index, method, &requests) {
        Ok(a) => a.iter().filter(|a| a.correct()).count(),
        Err(e) => panic!("{e}"),
    };
    let (seed, embedding, fused) = (
        right(Method::Seed),
        right(Method::Embedding),
        right(Method::Fused),
    );
    assert!(embedding >= 60, "embedding {embedding}/72");
    assert!(fused >= 58, "fused {fused}/72");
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
