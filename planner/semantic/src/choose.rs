//! Skill selection (seed 7.2.3.1 and 7.2.5.2).
//!
//! 1. Tag the utterance; its nouns, verbs and adjectives that the memory knows are the words.
//! 2. For every word `w` and every object class `o` on the table, `S(w, o)` is the Jaccard
//!    index of the atoms around `w` and around `o` (eq. 7.1): the cells of Table 7.1.
//! 3. An object's score is its best word's score, `max_w S(w, o)` (the `max` of eq. 7.1).
//! 4. A skill can run when its tree can, with the objects present (see
//!    [`crate::skills::available_tree`]). Its score aggregates the scores of its objects that
//!    are on the table ([`Aggregation`]): by default their mean (the skill whose objects, taken
//!    together, relate best); [`Aggregation::Max`] is the seed's rule (the single best object
//!    picks the skill it belongs to). Ties go to the other aggregate, then to the earlier skill.
//!    The mean resists one generic object carrying a skill: with the four skills of
//!    `examples/skills-kitchen.yaml`, "I am so sleepy" gets tea by max (sugar is added to
//!    coffee) but coffee by mean; both agree on the seed's six utterances.
//! 5. A skill that can run but scores below [`RELATIVE_FLOOR`] times the score of a better
//!    skill that cannot run (some of its objects are missing) is not chosen: a thirsty person
//!    gets no sandwich because the cup is missing; the error names what is missing.
//!
//! Only objects on the table count; objects no skill uses (a teapot) still get a column.
//!
//! [`choose`] ranks by one of three scores ([`Method`]): the seed's (above), the
//! sentence-embedding score (the cosine of the request and the skill's nearest text, see
//! [`crate::embedding`]), or both fused: `embedding + FUSE_WEIGHT * seed / best seed` for the
//! skills whose embedding score is within [`FUSE_MARGIN`] of the best, the embedding alone for
//! the others (a skill none of whose objects the memory knows counts as the average known
//! skill). With an
//! embedding, a request whose best skill scores below [`FIT_THRESHOLD`] fits no skill
//! ([`SemanticError::NoSkillFits`]): "I am cold" with only kitchen skills. Both constants were
//! chosen on planner/semantic/tests/data/dev_requests.yaml and the skills' own examples; the
//! margin (0.02) on those and the first two held-out sets together (159 requests, each set
//! measured once before it was tuned on); the third held-out set (heldout_requests_v3.yaml)
//! was measured once after that.

use teamtree_tree::Node;

use crate::embedding::{Embedder, Nearest, SkillIndex};
use crate::error::{Result, SemanticError};
use crate::memory::{AtomSet, AtomText, ConceptId, SemanticMemory};
use crate::skills::{available_tree, object_class, SkillSet};
use crate::tagger::{tag, TaggedWord};

/// How a skill's score is made from the scores of its objects on the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Aggregation {
    /// Mean over the skill's object classes on the table.
    #[default]
    Mean,
    /// Best object (the seed's rule).
    Max,
}

/// See rule 5 of the module doc.
pub const RELATIVE_FLOOR: f64 = 0.25;

/// Weight of the seed's score (relative to the best skill's) in the fused score.
pub const FUSE_WEIGHT: f64 = 0.2;

/// Below this embedding similarity no skill fits the request.
pub const FIT_THRESHOLD: f32 = 0.4;

/// The seed's score breaks near-ties of the embedding only: it counts for the skills whose
/// embedding score is within this of the best skill's.
pub const FUSE_MARGIN: f32 = 0.02;

/// Which score ranks the skills.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The seed's: Jaccard over WordNet and commonsense atoms (eq. 7.1).
    #[default]
    Seed,
    /// Sentence embeddings only.
    Embedding,
    /// Embedding plus the seed's score.
    Fused,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Seed => "seed",
            Method::Embedding => "embedding",
            Method::Fused => "fused",
        }
    }
}

/// How [`choose`] scores: the method, the aggregation of the seed's object scores, and the
/// embedder with the skills' embedded texts (needed by [`Method::Embedding`] and
/// [`Method::Fused`]).
#[derive(Clone, Copy)]
pub struct Selection<'a> {
    pub method: Method,
    pub aggregation: Aggregation,
    pub embedding: Option<(&'a dyn Embedder, &'a SkillIndex)>,
    /// Skip skill texts equal to this (to score a skill's own example as a new request).
    pub leave_out: Option<&'a str>,
    /// Weight of the seed's score in [`Method::Fused`] ([`FUSE_WEIGHT`]).
    pub fuse_weight: f64,
    /// Embedding similarity below which no skill fits ([`FIT_THRESHOLD`]).
    pub fit_threshold: f32,
    /// In [`Method::Fused`], the seed's score counts only for skills whose embedding score is
    /// within this of the best one ([`FUSE_MARGIN`]).
    pub fuse_margin: f32,
}

impl<'a> Selection<'a> {
    /// The seed's method alone.
    pub fn seed(aggregation: Aggregation) -> Selection<'a> {
        Selection {
            method: Method::Seed,
            aggregation,
            embedding: None,
            leave_out: None,
            fuse_weight: FUSE_WEIGHT,
            fit_threshold: FIT_THRESHOLD,
            fuse_margin: FUSE_MARGIN,
        }
    }

    /// `method` with an embedder and the skills' embedded texts, default weights.
    pub fn with_embedding(
        method: Method,
        embedder: &'a dyn Embedder,
        index: &'a SkillIndex,
    ) -> Selection<'a> {
        Selection {
            method,
            embedding: Some((embedder, index)),
            ..Selection::seed(Aggregation::Mean)
        }
    }
}

/// Words × objects similarity scores, like the seed's Table 7.1.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreTable {
    /// The scored words (lemmas), in utterance order.
    pub words: Vec<String>,
    /// The object classes on the table, in the order given.
    pub objects: Vec<String>,
    /// `scores[w][o]`.
    pub scores: Vec<Vec<f64>>,
    /// Whether the memory knows each object (an unknown one scores 0 for every word).
    pub known: Vec<bool>,
}

impl ScoreTable {
    pub fn get(&self, word: &str, object: &str) -> Option<f64> {
        let w = self.words.iter().position(|x| x == word)?;
        let o = self.objects.iter().position(|x| x == object)?;
        Some(self.scores[w][o])
    }

    /// `max_w S(w, o)` and the word that gives it (the first, on ties).
    pub fn object_score(&self, object: &str) -> Option<(f64, usize)> {
        let o = self.objects.iter().position(|x| x == object)?;
        let mut best: Option<(f64, usize)> = None;
        for (w, row) in self.scores.iter().enumerate() {
            if best.is_none_or(|(s, _)| row[o] > s) {
                best = Some((row[o], w));
            }
        }
        best
    }

    /// The table as text, five decimals like Table 7.1.
    pub fn render(&self) -> String {
        let width = self.words.iter().map(String::len).max().unwrap_or(4).max(4);
        let col = |o: &String| o.len().max(7);
        let mut s = format!("{:width$}", "");
        for o in &self.objects {
            s.push_str(&format!("  {:>w$}", o, w = col(o)));
        }
        s.push('\n');
        for (w, row) in self.words.iter().zip(&self.scores) {
            s.push_str(&format!("{w:width$}"));
            for (o, v) in self.objects.iter().zip(row) {
                s.push_str(&format!("  {:>w$.5}", v, w = col(o)));
            }
            s.push('\n');
        }
        s
    }
}

/// How one skill fared.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillScore {
    pub skill: usize,
    /// The score the ranking uses (the method's; also when it cannot run).
    pub score: f64,
    /// The seed's score: the aggregate of its objects on the table (0 without any).
    pub seed: f64,
    /// Whether the memory knows any of its objects on the table (if not, `seed` is 0 for want
    /// of knowledge, not of relation; the fused score then counts it as average).
    pub seed_known: bool,
    /// Its nearest text and similarity, when an embedding was used.
    pub embedding: Option<Nearest>,
    /// Best score among its objects on the table.
    pub max: f64,
    /// Mean score over its objects on the table.
    pub mean: f64,
    /// Its best object on the table.
    pub best_object: Option<String>,
    /// The tree that can run with the objects present, if any.
    pub tree: Option<Node>,
    /// Its objects that are not on the table.
    pub missing: Vec<String>,
}

/// Why the winner won: the best word–object pair and the atoms they share, nearest first.
#[derive(Debug, Clone, PartialEq)]
pub struct Explanation {
    pub word: String,
    pub object: String,
    pub score: f64,
    pub shared: usize,
    pub word_atoms: usize,
    pub object_atoms: usize,
    pub atoms: Vec<AtomText>,
}

/// The result of [`choose_skill`].
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// Index into the skill set.
    pub skill: usize,
    /// The winning object (class).
    pub object: String,
    /// The chosen skill's tree, as far as it can run with the objects present.
    pub tree: Node,
    pub tagged: Vec<TaggedWord>,
    pub table: ScoreTable,
    /// Every skill: those that can run first, each group best first.
    pub ranking: Vec<SkillScore>,
    pub explanation: Explanation,
    pub method: Method,
}

/// The scored words of an utterance: content words the memory knows, each lemma once.
fn scored_words(memory: &SemanticMemory, tagged: &[TaggedWord]) -> Vec<(String, ConceptId)> {
    let mut out: Vec<(String, ConceptId)> = Vec::new();
    for w in tagged.iter().filter(|w| w.is_content()) {
        let found = memory
            .concept(&w.lemma)
            .map(|c| (w.lemma.clone(), c))
            .or_else(|| memory.concept(&w.text).map(|c| (w.text.clone(), c)));
        if let Some((lemma, c)) = found {
            if !out.iter().any(|(l, _)| *l == lemma) {
                out.push((lemma, c));
            }
        }
    }
    out
}

/// Score an utterance against the objects on the table (the object names are reduced to
/// their classes; unknown objects score 0).
pub fn score_table(
    memory: &SemanticMemory,
    utterance: &str,
    objects: &[String],
) -> Result<(Vec<TaggedWord>, ScoreTable)> {
    let tagged = tag(memory.wordnet(), utterance);
    let table = table_for(memory, scored_words(memory, &tagged), objects);
    if table.words.is_empty() {
        let tagged_text = tagged
            .iter()
            .map(|w| format!("{}/{}", w.text, w.tag))
            .collect::<Vec<_>>()
            .join(" ");
        return Err(SemanticError::NoKnownWord {
            utterance: utterance.to_string(),
            tagged: tagged_text,
        });
    }
    Ok((tagged, table))
}

/// The seed's score table for the scored words (no rows when there are none).
fn table_for(
    memory: &SemanticMemory,
    words: Vec<(String, ConceptId)>,
    objects: &[String],
) -> ScoreTable {
    let mut classes: Vec<String> = Vec::new();
    for o in objects {
        let c = object_class(o);
        if !c.is_empty() && !classes.contains(&c) {
            classes.push(c);
        }
    }
    let object_atoms: Vec<AtomSet> = classes
        .iter()
        .filter(|_| !words.is_empty())
        .map(|o| {
            memory
                .object_concept(o)
                .map(|c| memory.atoms(c))
                .unwrap_or_default()
        })
        .collect();
    let scores = words
        .iter()
        .map(|(_, c)| {
            let a = memory.atoms(*c);
            object_atoms.iter().map(|b| a.jaccard(b)).collect()
        })
        .collect();
    let known = classes
        .iter()
        .map(|o| memory.object_concept(o).is_some())
        .collect();
    ScoreTable {
        words: words.into_iter().map(|(w, _)| w).collect(),
        objects: classes,
        scores,
        known,
    }
}

/// Choose the skill for `utterance` with `objects` on the table (see the module doc for the
/// rule). Errors: no known word; no skill can run with these objects; nothing on the table
/// relates to any word.
pub fn choose_skill(
    memory: &SemanticMemory,
    skills: &SkillSet,
    utterance: &str,
    objects: &[String],
) -> Result<Choice> {
    choose_skill_with(memory, skills, utterance, objects, Aggregation::default())
}

/// [`choose_skill`] with a chosen [`Aggregation`].
pub fn choose_skill_with(
    memory: &SemanticMemory,
    skills: &SkillSet,
    utterance: &str,
    objects: &[String],
    aggregation: Aggregation,
) -> Result<Choice> {
    choose(
        memory,
        skills,
        utterance,
        objects,
        &Selection::seed(aggregation),
    )
}

/// One skill's seed score from the table.
fn seed_score(
    skill: usize,
    skills: &SkillSet,
    table: &ScoreTable,
    aggregation: Aggregation,
) -> SkillScore {
    let present = |o: &str| table.objects.iter().any(|x| x == o);
    let s = &skills.skills[skill];
    let (on, missing): (Vec<String>, Vec<String>) =
        s.objects().into_iter().partition(|o| present(o));
    let tree = available_tree(&s.tree, &present);
    let mut best: Option<(f64, String)> = None;
    let mut sum = 0.0;
    for o in &on {
        let v = table.object_score(o).map_or(0.0, |(v, _)| v);
        sum += v;
        if best.as_ref().is_none_or(|(b, _)| v > *b) {
            best = Some((v, o.clone()));
        }
    }
    let max = best.as_ref().map_or(0.0, |b| b.0);
    let mean = if on.is_empty() {
        0.0
    } else {
        sum / on.len() as f64
    };
    let seed = match aggregation {
        Aggregation::Mean => mean,
        Aggregation::Max => max,
    };
    let seed_known = on.iter().any(|o| {
        table
            .objects
            .iter()
            .position(|x| x == o)
            .and_then(|i| table.known.get(i).copied())
            .unwrap_or(false)
    });
    SkillScore {
        skill,
        score: seed,
        seed,
        seed_known,
        embedding: None,
        max,
        mean,
        best_object: best.map(|b| b.1),
        tree,
        missing,
    }
}

/// Put the method's score on every skill; with an embedding, `Err` when nothing fits.
fn apply_method(
    ranking: &mut [SkillScore],
    skills: &SkillSet,
    utterance: &str,
    selection: &Selection,
) -> Result<()> {
    if selection.method == Method::Seed {
        return Ok(());
    }
    let Some((embedder, index)) = selection.embedding else {
        return Err(SemanticError::Embedding {
            model: "no model".to_string(),
            text: utterance.to_string(),
            source: format!(
                "the {} method needs a sentence-embedding model",
                selection.method.name()
            )
            .into(),
        });
    };
    let request = index.embed_request(embedder, utterance)?;
    let nearest = index.nearest(&request, selection.leave_out);
    let best_seed = ranking.iter().map(|r| r.seed).fold(0.0, f64::max);
    let relative = |r: &SkillScore| {
        if best_seed > 0.0 {
            r.seed / best_seed
        } else {
            0.0
        }
    };
    let known: Vec<f64> = ranking
        .iter()
        .filter(|r| r.seed_known)
        .map(relative)
        .collect();
    // A skill whose objects the memory does not know (a learned skill's blue_leg) has no seed
    // evidence either way: it counts as the average known skill.
    let average = if known.is_empty() {
        0.0
    } else {
        known.iter().sum::<f64>() / known.len() as f64
    };
    let best_embedding = nearest.iter().map(|n| n.score).fold(f32::MIN, f32::max);
    for r in ranking.iter_mut() {
        let n = nearest.get(r.skill).cloned().unwrap_or(Nearest {
            score: 0.0,
            text: String::new(),
        });
        let seed_term = if r.seed_known { relative(r) } else { average };
        let near_best = best_embedding - n.score <= selection.fuse_margin;
        r.score = match selection.method {
            Method::Fused if near_best => f64::from(n.score) + selection.fuse_weight * seed_term,
            _ => f64::from(n.score),
        };
        r.embedding = Some(n);
    }
    let Some(top) = ranking
        .iter()
        .filter_map(|r| r.embedding.as_ref().map(|n| (r.skill, n)))
        .max_by(|a, b| a.1.score.total_cmp(&b.1.score))
    else {
        return Ok(());
    };
    if top.1.score < selection.fit_threshold {
        return Err(SemanticError::NoSkillFits {
            utterance: utterance.to_string(),
            best: skills.skills[top.0].name.clone(),
            nearest: top.1.text.clone(),
            score: top.1.score,
            threshold: selection.fit_threshold,
        });
    }
    Ok(())
}

/// Choose the skill for `utterance` with `objects` on the table, scored as `selection` says
/// (see the module doc).
pub fn choose(
    memory: &SemanticMemory,
    skills: &SkillSet,
    utterance: &str,
    objects: &[String],
    selection: &Selection,
) -> Result<Choice> {
    let (tagged, table) = match selection.method {
        // The embedding alone needs no word scores (3-4 ms of atoms), only the objects.
        Method::Embedding => (
            tag(memory.wordnet(), utterance),
            table_for(memory, Vec::new(), objects),
        ),
        _ => match score_table(memory, utterance, objects) {
            Ok(t) => t,
            Err(SemanticError::NoKnownWord { .. }) if selection.method != Method::Seed => (
                tag(memory.wordnet(), utterance),
                table_for(memory, Vec::new(), objects),
            ),
            Err(e) => return Err(e),
        },
    };
    let mut ranking: Vec<SkillScore> = (0..skills.skills.len())
        .map(|i| seed_score(i, skills, &table, selection.aggregation))
        .collect();
    apply_method(&mut ranking, skills, utterance, selection)?;
    ranking.sort_by(|a, b| {
        (b.tree.is_some())
            .cmp(&a.tree.is_some())
            .then(b.score.total_cmp(&a.score))
            .then((b.max + b.mean).total_cmp(&(a.max + a.mean)))
            .then(a.skill.cmp(&b.skill))
    });
    let present_text = table.objects.join(", ");
    let Some(top) = ranking.first().filter(|r| r.tree.is_some()) else {
        let missing = ranking
            .iter()
            .map(|r| {
                format!(
                    "{} lacks {}",
                    skills.skills[r.skill].name,
                    r.missing.join(", ")
                )
            })
            .collect::<Vec<_>>()
            .join("; ");
        return Err(SemanticError::NoSkillAvailable {
            present: present_text,
            missing,
        });
    };
    if let Some(better) = ranking
        .iter()
        .find(|r| r.tree.is_none() && r.score > top.score)
    {
        let floor = better.score * RELATIVE_FLOOR;
        if top.score < floor {
            return Err(SemanticError::BestSkillLacks {
                utterance: utterance.to_string(),
                best: skills.skills[better.skill].name.clone(),
                missing: better.missing.join(", "),
                fallback: skills.skills[top.skill].name.clone(),
                score: top.score,
                floor,
            });
        }
    }
    if top.score <= 0.0 && selection.method == Method::Seed {
        return Err(SemanticError::NoRelation {
            utterance: utterance.to_string(),
            words: table.words.join(", "),
            present: present_text,
        });
    }
    let object = top.best_object.clone().unwrap_or_default();
    let (score, w) = table.object_score(&object).unwrap_or((0.0, 0));
    let word = table.words.get(w).cloned().unwrap_or_default();
    let explanation = match (memory.concept(&word), memory.object_concept(&object)) {
        (Some(wc), Some(oc)) => {
            let (wa, oa) = (memory.atoms(wc), memory.atoms(oc));
            Explanation {
                word: word.clone(),
                object: object.clone(),
                score,
                shared: wa.shared(&oa),
                word_atoms: wa.len(),
                object_atoms: oa.len(),
                atoms: memory.shared_atoms(wc, oc, 5),
            }
        }
        _ => Explanation {
            word,
            object: object.clone(),
            score,
            shared: 0,
            word_atoms: 0,
            object_atoms: 0,
            atoms: Vec::new(),
        },
    };
    let tree = top
        .tree
        .clone()
        .unwrap_or_else(|| skills.skills[top.skill].tree.clone());
    Ok(Choice {
        skill: top.skill,
        object,
        tree,
        tagged,
        table,
        ranking,
        explanation,
        method: selection.method,
    })
}
