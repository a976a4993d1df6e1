//! `teamtree ask "It is hot outside"`: choose a skill from an utterance and the objects on the
//! table (seed chapter 7), print the tagged words, the word × object score table (like the
//! seed's Table 7.1), the chosen object and skill, and why. By default the score fuses a
//! sentence embedding (all-MiniLM-L6-v2, run locally) with the seed's; `--method seed` is the
//! seed's alone. Exit code 1 when no skill fits what was said (the robot says so and asks),
//! 2 when no word is known (seed method) or no skill can run with the objects given, 3 when the
//! embedding model is missing.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use teamtree_embed::SkillEmbedding;
use teamtree_semantic::{
    choose, Aggregation, Choice, DialogueOutcome, MemoryConfig, Method, RefineDialogue, Selection,
    SemanticError, SemanticMemory, SkillSet, Turn, DEFAULT_WORDNET_DIR,
};

use super::CliError;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AskMethod {
    /// The seed's: Jaccard over WordNet and commonsense atoms.
    Seed,
    /// Sentence embeddings only (the skills' names, descriptions, words and examples).
    Embedding,
    /// Embedding plus the seed's score.
    Fused,
}

/// The skills used when `--skills` is not given.
const DEFAULT_SKILLS: &str = include_str!("../../examples/skills.yaml");

#[derive(clap::Args, Debug, Clone)]
pub struct AskArgs {
    /// What the person said, e.g. "It is hot outside".
    pub utterance: String,
    /// Objects on the table, comma-separated (default: every object the skills use).
    #[arg(long, value_delimiter = ',')]
    pub objects: Vec<String>,
    /// Skills file (YAML; default: the built-in copy of examples/skills.yaml).
    #[arg(long)]
    pub skills: Option<PathBuf>,
    /// WordNet 3.0 database directory (Debian package wordnet-base).
    #[arg(long, default_value = DEFAULT_WORDNET_DIR)]
    pub wordnet: PathBuf,
    /// Commonsense relation table replacing the built-in one (`concept -> relation -> concept`).
    #[arg(long)]
    pub commonsense: Option<PathBuf>,
    /// Atom radius around a concept (1: its own atoms; 2: also its neighbours'; 3: two hops).
    #[arg(long, default_value_t = 3)]
    pub radius: usize,
    /// How a skill's score is made from its objects' scores: mean (default) or max (the seed's
    /// rule: the best object picks its skill).
    #[arg(long, default_value = "mean", value_parser = ["mean", "max"])]
    pub aggregate: String,
    /// Answers for the refinement dialogue, comma-separated (e.g. "yes,no"): runs it and prints
    /// the resulting tree.
    #[arg(long, value_delimiter = ',')]
    pub answers: Option<Vec<String>>,
    /// How skills are scored.
    #[arg(long, value_enum, default_value_t = AskMethod::Fused)]
    pub method: AskMethod,
    /// Directory of the sentence-embedding model (default: $TEAMTREE_EMBED_MODEL, else
    /// ~/.local/share/teamtree/all-MiniLM-L6-v2, which scripts/setup fills).
    #[arg(long)]
    pub embed_model: Option<PathBuf>,
    /// Also print the load time and the choice's latency (median and max of 50 runs).
    #[arg(long)]
    pub bench: bool,
    /// One JSON document on standard output: utterance, method, tagged, words, ranking (skill,
    /// score, seed, embedding {score, text}, max, mean, best_object, missing, runnable), chosen
    /// (skill, object, score, tree), why (word, object, shared, atoms, nearest), and with
    /// --answers the dialogue (turns, outcome, tree). When no skill fits: utterance, method,
    /// chosen null, no_fit (best, nearest, score, threshold), said.
    #[arg(long)]
    pub json: bool,
}

/// The refinement dialogue run on the given answers: the turns, and how it ended.
struct Refined {
    turns: Vec<(&'static str, String)>,
    /// "run", "declined" or "unfinished" (the answers ran out).
    outcome: &'static str,
    tree: Option<String>,
    dropped: Vec<String>,
    chosen: Vec<String>,
}

fn refine(
    skill: &teamtree_semantic::Skill,
    tree: &teamtree_tree::Node,
    object: &str,
    answers: &[String],
) -> Refined {
    let mut out = Refined {
        turns: Vec::new(),
        outcome: "unfinished",
        tree: None,
        dropped: Vec::new(),
        chosen: Vec::new(),
    };
    let objects = [object.to_string()];
    let mut dialogue = RefineDialogue::new(skill, tree, &objects);
    let mut turn = dialogue.turn();
    let mut given = answers.iter();
    loop {
        match turn {
            Turn::Ask(q) => {
                out.turns.push(("robot", q.to_string()));
                let Some(a) = given.next() else {
                    return out;
                };
                out.turns.push(("person", a.clone()));
                turn = dialogue.answer(a);
            }
            Turn::Done(DialogueOutcome::Declined) => {
                out.outcome = "declined";
                return out;
            }
            Turn::Done(DialogueOutcome::Run {
                tree,
                dropped,
                chosen,
            }) => {
                out.outcome = "run";
                out.tree = Some(tree.to_string());
                out.dropped = dropped;
                out.chosen = chosen;
                return out;
            }
        }
    }
}

/// The model and the skills' embedded texts, for the embedding methods.
struct Embedded {
    skills: SkillEmbedding,
    load_ms: f64,
}

fn load_embedding(args: &AskArgs, skills: &SkillSet) -> Result<Option<Embedded>, CliError> {
    if args.method == AskMethod::Seed {
        return Ok(None);
    }
    let t = Instant::now();
    let loaded =
        SkillEmbedding::load(args.embed_model.as_deref(), skills).map_err(CliError::runtime)?;
    Ok(Some(Embedded {
        skills: loaded,
        load_ms: t.elapsed().as_secs_f64() * 1e3,
    }))
}

fn selection<'a>(args: &AskArgs, embedded: &'a Option<Embedded>) -> Selection<'a> {
    let aggregation = if args.aggregate == "max" {
        Aggregation::Max
    } else {
        Aggregation::Mean
    };
    let method = match args.method {
        AskMethod::Seed => Method::Seed,
        AskMethod::Embedding => Method::Embedding,
        AskMethod::Fused => Method::Fused,
    };
    match embedded {
        Some(e) => e.skills.selection(method, aggregation),
        None => Selection::seed(aggregation),
    }
}

/// No skill fits: the robot says so and asks; exit 1 (nothing to do yet).
fn no_fit(args: &AskArgs, e: &SemanticError) -> Result<ExitCode, CliError> {
    let said = format!(
        "Sorry, I don't know how to help with \"{}\". What would you like me to do?",
        args.utterance.trim()
    );
    if args.json {
        let no_fit = match e {
            SemanticError::NoSkillFits {
                best,
                nearest,
                score,
                threshold,
                ..
            } => {
                serde_json::json!({"best": best, "nearest": nearest, "score": score, "threshold": threshold})
            }
            _ => serde_json::Value::Null,
        };
        let v = serde_json::json!({
            "utterance": args.utterance,
            "method": method_name(args.method),
            "chosen": null,
            "no_fit": no_fit,
            "said": said,
        });
        println!("{v}");
    } else {
        println!("robot: {said}");
        eprintln!("{e}");
    }
    Ok(ExitCode::from(1))
}

fn method_name(m: AskMethod) -> &'static str {
    match m {
        AskMethod::Seed => "seed",
        AskMethod::Embedding => "embedding",
        AskMethod::Fused => "fused",
    }
}

pub fn run(args: &AskArgs) -> Result<ExitCode, CliError> {
    let skills = match &args.skills {
        Some(path) => SkillSet::load(path),
        None => SkillSet::from_yaml(DEFAULT_SKILLS, "built-in examples/skills.yaml"),
    }
    .map_err(CliError::input)?;
    let config = MemoryConfig {
        wordnet_dir: args.wordnet.clone(),
        commonsense: args.commonsense.clone(),
        radius: args.radius,
    };
    let t0 = Instant::now();
    let memory = SemanticMemory::load(&config).map_err(CliError::input)?;
    let embedded = load_embedding(args, &skills)?;
    let load_ms = t0.elapsed().as_secs_f64() * 1e3;
    let objects: Vec<String> = if args.objects.is_empty() {
        skills.objects()
    } else {
        args.objects
            .iter()
            .map(|o| o.trim().to_string())
            .filter(|o| !o.is_empty())
            .collect()
    };
    let sel = selection(args, &embedded);
    let t1 = Instant::now();
    let result = choose(&memory, &skills, &args.utterance, &objects, &sel);
    let first_ms = t1.elapsed().as_secs_f64() * 1e3;
    let choice: Choice = match result {
        Ok(c) => c,
        Err(e @ SemanticError::NoSkillFits { .. }) => return no_fit(args, &e),
        Err(e @ SemanticError::Embedding { .. }) => return Err(CliError::runtime(e)),
        // Nothing to choose (no known word, no skill, no relation) is the input's: exit 2.
        Err(e) => return Err(CliError::input(e)),
    };
    let refined = args.answers.as_ref().map(|answers| {
        refine(
            &skills.skills[choice.skill],
            &choice.tree,
            &choice.object,
            answers,
        )
    });
    if args.json {
        let skill = &skills.skills[choice.skill];
        let ex = &choice.explanation;
        let v = serde_json::json!({
            "utterance": args.utterance,
            "method": method_name(args.method),
            "tagged": choice.tagged.iter().map(|w| serde_json::json!({"word": w.text, "tag": w.tag.to_string()})).collect::<Vec<_>>(),
            "words": choice.table.words,
            "ranking": choice.ranking.iter().map(|r| serde_json::json!({
                "skill": skills.skills[r.skill].name,
                "score": r.score,
                "seed": r.seed,
                "embedding": r.embedding.as_ref().map(|n| serde_json::json!({"score": n.score, "text": n.text})),
                "max": r.max,
                "mean": r.mean,
                "best_object": r.best_object,
                "missing": r.missing,
                "runnable": r.tree.is_some(),
            })).collect::<Vec<_>>(),
            "chosen": {
                "skill": skill.name,
                "object": choice.object,
                "score": choice.ranking.first().map_or(0.0, |r| r.score),
                "tree": choice.tree.to_string(),
            },
            "why": {
                "word": ex.word,
                "object": ex.object,
                "shared": ex.shared,
                "atoms": ex.atoms.iter().map(|a| a.to_string()).collect::<Vec<_>>(),
                "nearest": choice.ranking.first().and_then(|r| r.embedding.as_ref()).map(|n| serde_json::json!({"score": n.score, "text": n.text})),
            },
            "dialogue": refined.as_ref().map(|d| serde_json::json!({
                "turns": d.turns.iter().map(|(who, text)| serde_json::json!({"speaker": who, "text": text})).collect::<Vec<_>>(),
                "outcome": d.outcome,
                "tree": d.tree,
                "dropped": d.dropped,
                "chosen": d.chosen,
            })),
        });
        println!("{v}");
        return Ok(ExitCode::SUCCESS);
    }

    let tagged: Vec<String> = choice
        .tagged
        .iter()
        .map(|w| format!("{}/{}", w.text, w.tag))
        .collect();
    println!("tagged: {}", tagged.join(" "));
    println!("scored words (lemmas): {}", choice.table.words.join(", "));
    println!();
    print!("{}", choice.table.render());
    println!();
    println!(
        "skills (method {}; seed score: {} of their objects on the table; runnable first):",
        method_name(args.method),
        args.aggregate
    );
    for r in &choice.ranking {
        let s = &skills.skills[r.skill];
        let state = match (&r.tree, r.missing.is_empty()) {
            (None, _) => format!("cannot run, lacks {}", r.missing.join(", ")),
            (Some(_), true) => "all objects present".to_string(),
            (Some(_), false) => format!("runs without {}", r.missing.join(", ")),
        };
        let near = r.embedding.as_ref().map_or(String::new(), |n| {
            format!("embedding {:.3} near \"{}\"; ", n.score, n.text)
        });
        println!(
            "  {:20} {:.5}  ({near}seed max {:.5} via {:10} mean {:.5})  {state}",
            s.name,
            r.score,
            r.max,
            r.best_object.as_deref().unwrap_or("-"),
            r.mean
        );
    }
    let skill = &skills.skills[choice.skill];
    let ex = &choice.explanation;
    println!();
    let top_score = choice.ranking.first().map_or(0.0, |r| r.score);
    println!(
        "chosen skill: {} (score {top_score:.5}); winning object: {} ({:.5}, from '{}')",
        skill.name, choice.object, ex.score, ex.word
    );
    println!("tree: {}", choice.tree);
    println!(
        "why: '{}' and '{}' share {} atoms ({} around '{}', {} around '{}'); nearest:",
        ex.word, ex.object, ex.shared, ex.word_atoms, ex.word, ex.object_atoms, ex.object
    );
    for a in &ex.atoms {
        println!("  {a}");
    }

    if let Some(d) = &refined {
        println!();
        for (who, text) in &d.turns {
            println!("{:7} {text}", format!("{who}:"));
        }
        match d.outcome {
            "declined" => println!("declined: {} will not run", skill.name),
            "run" => {
                if !d.dropped.is_empty() {
                    println!("dropped: {}", d.dropped.join(", "));
                }
                if !d.chosen.is_empty() {
                    println!("chosen: {}", d.chosen.join(", "));
                }
                println!("final tree: {}", d.tree.as_deref().unwrap_or_default());
            }
            _ => println!("(no more answers given; dialogue stops here)"),
        }
    }

    if args.bench {
        let mut times = Vec::with_capacity(50);
        for _ in 0..50 {
            let t = Instant::now();
            let _ = choose(&memory, &skills, &args.utterance, &objects, &sel);
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        println!();
        println!(
            "bench: load {load_ms:.1} ms (of it the embedding model and the skills' texts {:.1} ms; {} synsets, {} lemmas, {} commonsense atoms); choice: first {first_ms:.2} ms, median {:.2} ms, max {:.2} ms over 50",
            embedded.as_ref().map_or(0.0, |e| e.load_ms),
            memory.wordnet().synset_count(),
            memory.wordnet().lemma_count(),
            memory.commonsense_atoms(),
            times[25],
            times[49]
        );
    }
    Ok(ExitCode::SUCCESS)
}
