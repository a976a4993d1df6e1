//! Skill selection accuracy and latency on labelled requests, per method (issue 17).
//!
//! cargo run --release -p teamtree-embed --example skill_accuracy [-- REQUESTS.yaml]
//! (default: planner/semantic/tests/data/heldout_requests.yaml, skills examples/skills-home.yaml)

use std::path::PathBuf;
use std::time::Instant;

use teamtree_embed::requests::{answer_all, answer_with, load_requests, Request};
use teamtree_embed::{locate, MiniLm};
use teamtree_semantic::{MemoryConfig, Method, Selection, SemanticMemory, SkillIndex, SkillSet};

/// The (threshold, weight, margin) tried by `--tune`.
fn grid() -> Vec<(f32, f64, f32)> {
    let mut out = Vec::new();
    for threshold in [0.35f32, 0.4, 0.42, 0.45] {
        for weight in [0.05, 0.1, 0.2, 0.3] {
            for margin in [0.02f32, 0.05, 0.1, f32::INFINITY] {
                out.push((threshold, weight, margin));
            }
        }
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let requests = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("planner/semantic/tests/data/heldout_requests.yaml"));
    let requests = load_requests(&requests)?;
    let start = Instant::now();
    let memory = SemanticMemory::load(&MemoryConfig::default())?;
    let skills = SkillSet::load(&root.join("examples/skills-home.yaml"))?;
    let model = MiniLm::load(&locate(None)?)?;
    let index = SkillIndex::new(&skills, &model)?;
    println!(
        "load (WordNet, model, {} skills' texts): {:.2} s",
        skills.skills.len(),
        start.elapsed().as_secs_f64()
    );
    if std::env::args().any(|a| a == "--scores") {
        for r in &requests {
            let v = index.embed_request(&model, &r.say)?;
            let mut near: Vec<(f32, &str, String)> = index
                .nearest(&v, None)
                .into_iter()
                .zip(&skills.skills)
                .map(|(n, s)| (n.score, s.name.as_str(), n.text))
                .collect();
            near.sort_by(|a, b| b.0.total_cmp(&a.0));
            println!(
                "{:<50} {:<16} | {:.3} {:<16} ({}) | {:.3} {}",
                r.say, r.skill, near[0].0, near[0].1, near[0].2, near[1].0, near[1].1
            );
        }
    }
    if std::env::args().any(|a| a == "--tune") {
        // Leave-one-out on the skills' own examples plus the given requests.
        let mut own: Vec<(String, String)> = Vec::new();
        for s in &skills.skills {
            for e in &s.examples {
                own.push((e.clone(), s.name.clone()));
            }
        }
        println!("weight threshold margin  requests  own examples (left out)");
        for (threshold, weight, margin) in grid() {
            {
                let mut sel = Selection::with_embedding(Method::Fused, &model, &index);
                sel.fuse_weight = weight;
                sel.fit_threshold = threshold;
                sel.fuse_margin = margin;
                let a = answer_with(&memory, &skills, &sel, &requests)?;
                let right = a.iter().filter(|a| a.correct()).count();
                let mut own_right = 0;
                for (text, skill) in &own {
                    sel.leave_out = Some(text);
                    let one = [Request {
                        say: text.clone(),
                        skill: skill.clone(),
                    }];
                    own_right += answer_with(&memory, &skills, &sel, &one)?
                        .iter()
                        .filter(|a| a.correct())
                        .count();
                }
                println!(
                    "{weight:>6} {threshold:>9} {margin:>6}  {right:>3}/{:<3}    {own_right:>3}/{}",
                    a.len(),
                    own.len()
                );
            }
        }
        return Ok(());
    }
    for method in [Method::Seed, Method::Embedding, Method::Fused] {
        let answers = answer_all(&memory, &skills, &model, &index, method, &requests)?;
        let right = answers.iter().filter(|a| a.correct()).count();
        let mut times: Vec<f64> = answers
            .iter()
            .map(|a| a.took.as_secs_f64() * 1000.0)
            .collect();
        times.sort_by(f64::total_cmp);
        let median = times.get(times.len() / 2).copied().unwrap_or(0.0);
        let max = times.last().copied().unwrap_or(0.0);
        println!(
            "{:<10} {right:>3}/{:<3} ({:.1} %)  median {median:.1} ms  max {max:.1} ms",
            method.name(),
            answers.len(),
            100.0 * right as f64 / answers.len().max(1) as f64
        );
        for a in answers.iter().filter(|a| !a.correct()) {
            println!(
                "    {:<60} want {:<18} got {}",
                a.request.say, a.request.skill, a.got
            );
        }
    }
    Ok(())
}
