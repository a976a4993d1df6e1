//! Semantic memory: WordNet synsets and lemmas plus the commonsense table, as one graph whose
//! edges are the atoms `(relation, concept, concept)` of seed section 7.1, and the Jaccard
//! similarity of eq. 7.1 between the atoms around two concepts.

use std::path::PathBuf;

use crate::commonsense::{parse_table, DEFAULT_TABLE};
use crate::error::{Result, SemanticError};
use crate::lexicon::is_stop_word;
use crate::wordnet::{FastMap, Link, WnPos, WnRel, WordNet, SYNSET_BIT, WN_REL_NAMES};

/// Where the knowledge comes from, and how far around a concept its atoms are collected.
#[derive(Debug, Clone)]
pub struct MemoryConfig {
    /// WordNet 3.0 database directory (`index.*`, `data.*`, `*.exc`).
    pub wordnet_dir: PathBuf,
    /// A commonsense table replacing the built-in one.
    pub commonsense: Option<PathBuf>,
    /// Atom radius: the atoms around a concept are those touching a node fewer than `radius`
    /// hops away (1: the concept's own atoms; 2: also its neighbours' atoms; 3, the default:
    /// also theirs, which is how far a lemma reaches the words of its senses' glosses).
    pub radius: usize,
}

pub const DEFAULT_WORDNET_DIR: &str = "/usr/share/wordnet";

impl Default for MemoryConfig {
    fn default() -> Self {
        MemoryConfig {
            wordnet_dir: PathBuf::from(DEFAULT_WORDNET_DIR),
            commonsense: None,
            radius: 3,
        }
    }
}

/// A concept (a lemma, from WordNet or the commonsense table) in the memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ConceptId(pub(crate) u32);

/// An atom as text, e.g. `(causes, hot, thirst)` or `(hypernym, tea.n.01, beverage.n.01)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AtomText {
    pub relation: String,
    pub from: String,
    pub to: String,
}

impl std::fmt::Display for AtomText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} -> {} -> {}", self.from, self.relation, self.to)
    }
}

/// The atoms around one concept: sorted, unique atom keys.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AtomSet(Vec<u64>);

impl AtomSet {
    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Number of atoms in both sets.
    pub fn shared(&self, other: &AtomSet) -> usize {
        let (a, b) = (&self.0, &other.0);
        let (mut i, mut j, mut n) = (0, 0, 0);
        while i < a.len() && j < b.len() {
            match a[i].cmp(&b[j]) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => {
                    n += 1;
                    i += 1;
                    j += 1;
                }
            }
        }
        n
    }

    /// Jaccard index |A ∩ B| / (|A| + |B| - |A ∩ B|) (seed eq. 7.1); 0 when both are empty.
    pub fn jaccard(&self, other: &AtomSet) -> f64 {
        let shared = self.shared(other);
        let union = self.len() + other.len() - shared;
        if union == 0 {
            0.0
        } else {
            shared as f64 / union as f64
        }
    }
}

/// WordNet plus the commonsense table.
#[derive(Debug)]
pub struct SemanticMemory {
    wn: WordNet,
    /// Concepts of the commonsense table that WordNet lacks; ids follow WordNet's lemmas.
    extra: Vec<String>,
    extra_ids: FastMap<String, u32>,
    /// Commonsense links per concept.
    cs_links: FastMap<u32, Vec<Link>>,
    relations: Vec<String>,
    cs_atoms: usize,
    radius: usize,
}

fn pack(rel: u8, from: u32, to: u32) -> u64 {
    (u64::from(rel) << 58) | (u64::from(from) << 29) | u64::from(to)
}

fn unpack(key: u64) -> (u8, u32, u32) {
    (
        (key >> 58) as u8,
        ((key >> 29) & 0x1fff_ffff) as u32,
        (key & 0x1fff_ffff) as u32,
    )
}

impl SemanticMemory {
    /// Load WordNet and the commonsense table as `config` says.
    pub fn load(config: &MemoryConfig) -> Result<SemanticMemory> {
        let wn = WordNet::load(&config.wordnet_dir)?;
        let (table, name) = match &config.commonsense {
            Some(path) => (
                std::fs::read_to_string(path).map_err(|source| SemanticError::Read {
                    path: path.clone(),
                    source,
                })?,
                path.display().to_string(),
            ),
            None => (
                DEFAULT_TABLE.to_string(),
                "built-in commonsense table".to_string(),
            ),
        };
        SemanticMemory::from_parts(wn, &table, &name, config.radius)
    }

    /// Combine a loaded WordNet with a commonsense table text.
    pub fn from_parts(
        wn: WordNet,
        table: &str,
        source_name: &str,
        radius: usize,
    ) -> Result<SemanticMemory> {
        let atoms = parse_table(table, source_name)?;
        let mut mem = SemanticMemory {
            wn,
            extra: Vec::new(),
            extra_ids: FastMap::default(),
            cs_links: FastMap::default(),
            relations: WN_REL_NAMES.iter().map(|s| s.to_string()).collect(),
            cs_atoms: 0,
            radius: radius.max(1),
        };
        let mut seen = std::collections::HashSet::new();
        for atom in &atoms {
            let rel = match mem
                .relations
                .iter()
                .skip(WN_REL_NAMES.len())
                .position(|r| *r == atom.relation)
            {
                Some(p) => p + WN_REL_NAMES.len(),
                None => {
                    if mem.relations.len() >= 60 {
                        return Err(SemanticError::Commonsense {
                            source_name: source_name.to_string(),
                            line: atom.line,
                            what: "more than 48 distinct relations".to_string(),
                        });
                    }
                    mem.relations.push(atom.relation.clone());
                    mem.relations.len() - 1
                }
            } as u8;
            let a = mem.intern(&atom.from);
            let b = mem.intern(&atom.to);
            if a == b || !seen.insert((rel, a, b)) {
                continue;
            }
            mem.cs_links.entry(a).or_default().push(Link {
                rel,
                out: true,
                other: b,
            });
            mem.cs_links.entry(b).or_default().push(Link {
                rel,
                out: false,
                other: a,
            });
            mem.cs_atoms += 1;
        }
        Ok(mem)
    }

    fn intern(&mut self, concept: &str) -> u32 {
        if let Some(id) = self.wn.lemma_id(concept) {
            return id;
        }
        if let Some(id) = self.extra_ids.get(concept) {
            return *id;
        }
        let id = (self.wn.lemma_count() + self.extra.len()) as u32;
        self.extra.push(concept.to_string());
        self.extra_ids.insert(concept.to_string(), id);
        id
    }

    pub fn wordnet(&self) -> &WordNet {
        &self.wn
    }

    pub fn radius(&self) -> usize {
        self.radius
    }

    /// Number of commonsense atoms loaded.
    pub fn commonsense_atoms(&self) -> usize {
        self.cs_atoms
    }

    /// The concept for an exact lemma (`tea`, `ice_tea`), if WordNet or the table knows it.
    pub fn concept(&self, lemma: &str) -> Option<ConceptId> {
        self.wn
            .lemma_id(lemma)
            .or_else(|| self.extra_ids.get(lemma).copied())
            .map(ConceptId)
    }

    /// The concept for an object name: the name itself, else its noun base form (`cups`).
    pub fn object_concept(&self, name: &str) -> Option<ConceptId> {
        let key = crate::commonsense::concept_key(name);
        self.concept(&key).or_else(|| {
            self.wn
                .base_forms(&key, WnPos::Noun)
                .first()
                .and_then(|b| self.concept(b))
        })
    }

    pub fn concept_name(&self, id: ConceptId) -> &str {
        self.lemma_name(id.0)
    }

    fn lemma_name(&self, id: u32) -> &str {
        let n = self.wn.lemma_count();
        if (id as usize) < n {
            &self.wn.lemmas[id as usize]
        } else {
            self.extra.get(id as usize - n).map_or("?", String::as_str)
        }
    }

    fn node_name(&self, code: u32) -> String {
        if code & SYNSET_BIT != 0 {
            self.wn.synset_name(code & !SYNSET_BIT)
        } else {
            self.lemma_name(code).to_string()
        }
    }

    /// Lemma ids of the content words in a synset's definition.
    fn gloss_lemmas(&self, synset: u32) -> Vec<u32> {
        let mut out = Vec::new();
        for token in self
            .wn
            .definition(synset)
            .split(|c: char| !c.is_ascii_alphabetic())
        {
            if token.len() < 2 {
                continue;
            }
            let word = token.to_ascii_lowercase();
            if is_stop_word(&word) {
                continue;
            }
            let base = [WnPos::Noun, WnPos::Verb, WnPos::Adj]
                .into_iter()
                .find_map(|p| self.wn.base_forms(&word, p).into_iter().next());
            if let Some(id) = base.and_then(|b| self.wn.lemma_id(&b)) {
                if !out.contains(&id) {
                    out.push(id);
                }
            }
        }
        out
    }

    /// Every link at a node, as (relation, this node is `from`, other node code).
    fn for_links(&self, code: u32, f: &mut impl FnMut(u8, bool, u32)) {
        if code & SYNSET_BIT != 0 {
            let s = code & !SYNSET_BIT;
            for l in self.wn.links(s) {
                f(l.rel, l.out, l.other);
            }
            for lemma in self.gloss_lemmas(s) {
                f(WnRel::Gloss as u8, true, lemma);
            }
        } else {
            for s in self.wn.senses(code) {
                f(WnRel::Sense as u8, true, *s | SYNSET_BIT);
            }
            if let Some(links) = self.cs_links.get(&code) {
                for l in links {
                    f(l.rel, l.out, l.other);
                }
            }
        }
    }

    /// Breadth-first walk from a concept: calls `on_atom(key, depth)` for every atom touching a
    /// node at `depth < radius`.
    fn walk(&self, start: ConceptId, on_atom: &mut impl FnMut(u64, u8)) {
        let mut visited: FastMap<u32, ()> = FastMap::default();
        visited.insert(start.0, ());
        let mut frontier = vec![start.0];
        for depth in 0..self.radius {
            let mut next = Vec::new();
            let expand = depth + 1 < self.radius;
            for &node in &frontier {
                self.for_links(node, &mut |rel, out, other| {
                    let key = if out {
                        pack(rel, node, other)
                    } else {
                        pack(rel, other, node)
                    };
                    on_atom(key, depth as u8);
                    if expand && visited.insert(other, ()).is_none() {
                        next.push(other);
                    }
                });
            }
            frontier = next;
        }
    }

    /// The atoms around a concept (seed eq. 7.1's `Atom_w` / `Atom_i`).
    pub fn atoms(&self, concept: ConceptId) -> AtomSet {
        let mut keys = Vec::new();
        self.walk(concept, &mut |k, _| keys.push(k));
        keys.sort_unstable();
        keys.dedup();
        AtomSet(keys)
    }

    /// The atoms two concepts share, nearest first (by the sum of the hops from each), as text.
    pub fn shared_atoms(&self, a: ConceptId, b: ConceptId, limit: usize) -> Vec<AtomText> {
        let depths = |c: ConceptId| {
            let mut m: FastMap<u64, u8> = FastMap::default();
            self.walk(c, &mut |k, d| {
                let e = m.entry(k).or_insert(d);
                *e = (*e).min(d);
            });
            m
        };
        let (da, db) = (depths(a), depths(b));
        let mut both: Vec<(u8, bool, u64)> = da
            .iter()
            .filter_map(|(k, d)| {
                db.get(k)
                    .map(|e| (*d + *e, (unpack(*k).0 as usize) < WN_REL_NAMES.len(), *k))
            })
            .collect();
        both.sort_unstable();
        both.into_iter()
            .take(limit)
            .map(|(_, _, k)| self.describe(k))
            .collect()
    }

    /// An atom key as text.
    pub fn describe(&self, key: u64) -> AtomText {
        let (rel, from, to) = unpack(key);
        AtomText {
            relation: self
                .relations
                .get(rel as usize)
                .cloned()
                .unwrap_or_else(|| format!("rel{rel}")),
            from: self.node_name(from),
            to: self.node_name(to),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_round_trips() {
        let k = pack(13, 5 | SYNSET_BIT, 123_456);
        assert_eq!(unpack(k), (13, 5 | SYNSET_BIT, 123_456));
    }

    #[test]
    fn jaccard_of_sets() {
        let a = AtomSet(vec![1, 2, 3, 4]);
        let b = AtomSet(vec![3, 4, 5]);
        assert_eq!(a.shared(&b), 2);
        assert!((a.jaccard(&b) - 2.0 / 5.0).abs() < 1e-12);
        assert_eq!(AtomSet::default().jaccard(&AtomSet::default()), 0.0);
    }

    #[test]
    fn missing_wordnet_says_how_to_install() {
        let e = SemanticMemory::load(&MemoryConfig {
            wordnet_dir: PathBuf::from("/nonexistent/wn"),
            ..Default::default()
        })
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("apt-get install wordnet-base") && msg.contains("/nonexistent/wn"),
            "{msg}"
        );
    }
}
