//! Semantic skill selection (seed chapter 7): what a person says, and which objects are on the
//! table, choose the child of a SKILL node to run.
//!
//! - Lingual perception ([`tag`]): tokenise, tag nouns, verbs and adjectives with Penn tags,
//!   lemmatise. The dictionary is WordNet's own part-of-speech data and exception lists plus a
//!   closed-class word list and a few context rules (no GPL tagger).
//! - Semantic memory ([`SemanticMemory`]): WordNet 3.0 (Debian `wordnet-base`, parsed here
//!   from its `index.*`/`data.*`/`*.exc` files: senses, hypernyms, similar-to, derivations,
//!   antonyms, holonyms, glosses, ...) plus a small commonsense relation table written for
//!   this project in place of ConceptNet (`data/commonsense.txt`, built in, replaceable by a
//!   file). Every edge is an atom `(relation, concept, concept)` (seed 7.1).
//! - Similarity: the Jaccard index between the atoms around a spoken word and the atoms
//!   around an object (eq. 7.1). "Around" means the atoms touching a node at most two hops from
//!   the concept ([`MemoryConfig::radius`] = 3: lemma -> its synsets -> their hypernyms,
//!   gloss words, similar words, ...). The seed's optional sentence-embedding score is left out.
//! - Selection ([`choose_skill`]): an object scores its best word; a skill scores the mean of
//!   its objects on the table (or, as in the seed, its best one: [`Aggregation::Max`]), among
//!   the skills that can run with the objects present (see [`choose`] for the rule, its
//!   tie-breaks and the partial-object rules). [`SkillSet::skill_node`] builds the
//!   `(SKILL ...)` node for the runtime.
//! - Refinement ([`RefineDialogue`]): "Do you want tea?" — "Yes" — "Perfect! Do you want sugar
//!   in your tea?" — "No" gives the tea tree without its sugar node; the questions come from
//!   the optional parts of the tree (AND behaviors, OR alternatives).
//!
//! ```no_run
//! use teamtree_semantic::{choose_skill, MemoryConfig, SemanticMemory, SkillSet};
//! let memory = SemanticMemory::load(&MemoryConfig::default())?;
//! let skills = SkillSet::load("examples/skills.yaml".as_ref())?;
//! let objects: Vec<String> = ["cup", "tea", "sugar", "bread", "meat"].map(String::from).to_vec();
//! let choice = choose_skill(&memory, &skills, "It is hot outside", &objects)?;
//! println!("{} via {}", skills.skills[choice.skill].name, choice.object);
//! # Ok::<(), teamtree_semantic::SemanticError>(())
//! ```

pub mod choose;
pub mod commonsense;
pub mod dialogue;
pub mod embedding;
mod error;
pub mod lexicon;
pub mod memory;
pub mod skills;
pub mod tagger;
pub mod wordnet;

pub use choose::{
    choose, choose_skill, choose_skill_with, score_table, Aggregation, Choice, Explanation, Method,
    ScoreTable, Selection, SkillScore, FIT_THRESHOLD, FUSE_MARGIN, FUSE_WEIGHT,
};
pub use commonsense::{parse_table, CommonsenseAtom, DEFAULT_TABLE};
pub use dialogue::{classify_answer, Answer, DialogueOutcome, RefineDialogue, Turn};
pub use embedding::{cosine, EmbedFailure, Embedder, Nearest, SkillIndex};
pub use error::{Result, SemanticError};
pub use memory::{AtomSet, AtomText, ConceptId, MemoryConfig, SemanticMemory, DEFAULT_WORDNET_DIR};
pub use skills::{
    add_skill_to_file, available_tree, object_class, skill_entry_yaml, Skill, SkillSet,
};
pub use tagger::{tag, tokenize, TaggedWord, WordClass};
pub use wordnet::{WnPos, WordNet};
