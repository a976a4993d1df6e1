//! Load time and per-utterance latency of the skill choice, with the seed's six utterances
//! and Table 7.1's objects. Run: `cargo bench -p teamtree-semantic` (WordNet must be installed;
//! `TEAMTREE_WORDNET` overrides /usr/share/wordnet, `TEAMTREE_COMMONSENSE` the built-in table,
//! `TEAMTREE_RADIUS` the atom radius). Prints figures; asserts nothing.

use std::time::Instant;

use teamtree_semantic::{choose_skill, MemoryConfig, SemanticMemory, SkillSet};

const UTTERANCES: [&str; 6] = [
    "It is hot outside",
    "I am thirsty",
    "I need something to drink",
    "I am hungry",
    "I want to make a sandwich",
    "I need some food",
];

fn main() {
    let mut config = MemoryConfig::default();
    if let Ok(dir) = std::env::var("TEAMTREE_WORDNET") {
        config.wordnet_dir = dir.into();
    }
    if let Ok(path) = std::env::var("TEAMTREE_COMMONSENSE") {
        config.commonsense = Some(path.into());
    }
    if let Ok(r) = std::env::var("TEAMTREE_RADIUS") {
        config.radius = r.parse().unwrap_or(2);
    }
    let t = Instant::now();
    let memory = match SemanticMemory::load(&config) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let load = t.elapsed();
    println!(
        "load: {:.1} ms ({} synsets, {} lemmas, {} commonsense atoms)",
        load.as_secs_f64() * 1e3,
        memory.wordnet().synset_count(),
        memory.wordnet().lemma_count(),
        memory.commonsense_atoms()
    );
    let skills = match SkillSet::from_yaml(
        include_str!("../../../examples/skills.yaml"),
        "examples/skills.yaml",
    ) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let objects: Vec<String> = [
        "bread", "cheese", "cup", "lettuce", "meat", "sugar", "tea", "teapot",
    ]
    .map(String::from)
    .to_vec();
    let rounds = 20;
    for u in UTTERANCES {
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..rounds {
            let t = Instant::now();
            let c = choose_skill(&memory, &skills, u, &objects);
            times.push(t.elapsed().as_secs_f64() * 1e3);
            last = Some(c);
        }
        times.sort_by(f64::total_cmp);
        match last {
            Some(Ok(c)) => {
                println!(
                    "\n\"{u}\": {} via {} ({:.5}, word '{}'); median {:.2} ms, max {:.2} ms over {rounds}",
                    skills.skills[c.skill].name,
                    c.object,
                    c.explanation.score,
                    c.explanation.word,
                    times[rounds / 2],
                    times[rounds - 1]
                );
                print!("{}", c.table.render());
                for a in &c.explanation.atoms {
                    println!("    {a}");
                }
            }
            Some(Err(e)) => println!("\n\"{u}\": error {e}"),
            None => {}
        }
    }
}
