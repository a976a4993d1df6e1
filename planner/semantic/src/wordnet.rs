//! A loader for the WordNet 3.0 database files (format: wndb(5)): `index.{noun,verb,adj,adv}`
//! for lemmas and their senses in frequency order, `data.*` for synsets, pointers and glosses,
//! `*.exc` for irregular forms. Glosses are kept as text and read on demand.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::path::{Path, PathBuf};

use crate::error::{Result, SemanticError};

/// FNV-1a: fast enough for the many short keys here, and no extra dependency.
#[derive(Default, Clone, Copy)]
pub(crate) struct Fnv(u64);

impl Hasher for Fnv {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        let mut h = if self.0 == 0 {
            0xcbf2_9ce4_8422_2325
        } else {
            self.0
        };
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        self.0 = h;
    }
}

pub(crate) type FastMap<K, V> = HashMap<K, V, BuildHasherDefault<Fnv>>;

/// WordNet's four parts of speech (adjective satellites count as adjectives).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum WnPos {
    Noun,
    Verb,
    Adj,
    Adv,
}

impl WnPos {
    pub const ALL: [WnPos; 4] = [WnPos::Noun, WnPos::Verb, WnPos::Adj, WnPos::Adv];

    fn file(self) -> &'static str {
        match self {
            WnPos::Noun => "noun",
            WnPos::Verb => "verb",
            WnPos::Adj => "adj",
            WnPos::Adv => "adv",
        }
    }

    pub fn letter(self) -> char {
        match self {
            WnPos::Noun => 'n',
            WnPos::Verb => 'v',
            WnPos::Adj => 'a',
            WnPos::Adv => 'r',
        }
    }

    fn from_letter(c: &str) -> Option<WnPos> {
        Some(match c {
            "n" => WnPos::Noun,
            "v" => WnPos::Verb,
            "a" | "s" => WnPos::Adj,
            "r" => WnPos::Adv,
            _ => return None,
        })
    }

    pub(crate) fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

/// WordNet relations kept as atoms (each pair stored once, in one direction).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum WnRel {
    /// lemma -> synset: the word has this sense.
    Sense = 0,
    /// synset -> synset: hypernym (and instance hypernym).
    Hypernym = 1,
    SimilarTo = 2,
    Derivation = 3,
    Antonym = 4,
    AlsoSee = 5,
    Attribute = 6,
    Pertainym = 7,
    /// member, substance or part holonym: `from` is part of `to`.
    PartOf = 8,
    Entails = 9,
    Causes = 10,
    /// synset -> lemma: the lemma occurs in the synset's definition.
    Gloss = 11,
}

/// Names of the WordNet relations, indexed by `WnRel as u8`.
pub const WN_REL_NAMES: [&str; 12] = [
    "sense",
    "hypernym",
    "similar_to",
    "derivation",
    "antonym",
    "also_see",
    "attribute",
    "pertainym",
    "part_of",
    "entails",
    "wn_causes",
    "gloss",
];

/// One end of a stored pair, seen from the other end.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Link {
    pub rel: u8,
    /// true: this node is the pair's `from`.
    pub out: bool,
    pub other: u32,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Synset {
    pub pos: WnPos,
    /// Lemma id of the first word of the synset.
    pub head: u32,
    gloss_start: u32,
    gloss_end: u32,
}

#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LemmaInfo {
    /// Bit per [`WnPos`] the lemma has senses in.
    pub pos_mask: u8,
    /// Number of senses per part of speech (noun, verb, adj, adv).
    pub senses: [u16; 4],
    /// Semantically tagged senses (a frequency prior) per part of speech.
    pub tagged: [u16; 4],
}

/// The loaded database.
pub struct WordNet {
    dir: PathBuf,
    pub(crate) lemmas: Vec<String>,
    pub(crate) lemma_ids: FastMap<String, u32>,
    pub(crate) info: Vec<LemmaInfo>,
    /// CSR: lemma -> synset ids (noun senses first, each part of speech in sense order).
    sense_start: Vec<u32>,
    senses: Vec<u32>,
    pub(crate) synsets: Vec<Synset>,
    /// CSR: synset -> pointer links (to synsets) and member lemmas (as `Sense` links).
    link_start: Vec<u32>,
    links: Vec<Link>,
    /// Data file texts, one per part of speech (glosses are slices of these).
    texts: [String; 4],
    exceptions: [FastMap<String, Vec<String>>; 4],
}

impl std::fmt::Debug for WordNet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WordNet")
            .field("dir", &self.dir)
            .field("lemmas", &self.lemmas.len())
            .field("synsets", &self.synsets.len())
            .finish()
    }
}

/// The encoding of a node in a pair: lemma ids as is, synset ids with bit 28 set.
pub(crate) const SYNSET_BIT: u32 = 1 << 28;

fn read(dir: &Path, name: &str) -> Result<String> {
    let path = dir.join(name);
    if !path.is_file() {
        return Err(SemanticError::WordNetMissing {
            dir: dir.to_path_buf(),
            file: name.to_string(),
        });
    }
    std::fs::read_to_string(&path).map_err(|source| SemanticError::Read { path, source })
}

fn format_err(dir: &Path, file: &str, line: usize, what: impl Into<String>) -> SemanticError {
    SemanticError::WordNetFormat {
        path: dir.join(file),
        line,
        what: what.into(),
    }
}

struct RawPointer {
    from: u32,
    symbol: u8,
    pos: WnPos,
    offset: u32,
}

impl WordNet {
    /// Load WordNet from `dir` (Debian's `wordnet-base` installs it in `/usr/share/wordnet`).
    pub fn load(dir: &Path) -> Result<WordNet> {
        for pos in WnPos::ALL {
            for kind in ["index", "data"] {
                let name = format!("{kind}.{}", pos.file());
                if !dir.join(&name).is_file() {
                    return Err(SemanticError::WordNetMissing {
                        dir: dir.to_path_buf(),
                        file: name,
                    });
                }
            }
        }
        let mut texts: [String; 4] = Default::default();
        let mut index_texts: [String; 4] = Default::default();
        let mut exceptions: [FastMap<String, Vec<String>>; 4] = Default::default();
        for pos in WnPos::ALL {
            let i = pos as usize;
            texts[i] = read(dir, &format!("data.{}", pos.file()))?;
            index_texts[i] = read(dir, &format!("index.{}", pos.file()))?;
            // The exception lists are optional (morphology falls back to the suffix rules).
            let exc = dir.join(format!("{}.exc", pos.file()));
            if exc.is_file() {
                let text = std::fs::read_to_string(&exc)
                    .map_err(|source| SemanticError::Read { path: exc, source })?;
                for line in text.lines() {
                    let mut it = line.split_ascii_whitespace();
                    if let Some(form) = it.next() {
                        exceptions[i]
                            .entry(form.to_string())
                            .or_default()
                            .extend(it.map(str::to_string));
                    }
                }
            }
        }

        // Synsets from the data files, in offset order per part of speech.
        let mut synsets = Vec::with_capacity(120_000);
        let mut pos_base = [0u32; 4];
        let mut pos_offsets: [Vec<u32>; 4] = Default::default();
        let mut pointers: Vec<RawPointer> = Vec::with_capacity(400_000);
        let mut heads: Vec<String> = Vec::with_capacity(120_000);
        for pos in WnPos::ALL {
            let i = pos as usize;
            let file = format!("data.{}", pos.file());
            pos_base[i] = synsets.len() as u32;
            let text = &texts[i];
            let mut line_start = 0usize;
            for (lineno, line) in text.split('\n').enumerate() {
                let start = line_start;
                line_start += line.len() + 1;
                if line.is_empty() || line.starts_with(' ') {
                    continue;
                }
                let bad = |what: &str| format_err(dir, &file, lineno + 1, what);
                let (head, gloss) = match line.find(" | ") {
                    Some(bar) => (&line[..bar], (start + bar + 3, start + line.len())),
                    None => (line, (start + line.len(), start + line.len())),
                };
                let mut f = head.split_ascii_whitespace();
                let offset: u32 = f
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| bad("offset"))?;
                f.next(); // lex_filenum
                f.next(); // ss_type
                let w_cnt = f
                    .next()
                    .and_then(|s| usize::from_str_radix(s, 16).ok())
                    .ok_or_else(|| bad("w_cnt"))?;
                let mut head_word = None;
                for _ in 0..w_cnt {
                    let word = f.next().ok_or_else(|| bad("word"))?;
                    f.next(); // lex_id
                    if head_word.is_none() {
                        let bare = word.split('(').next().unwrap_or(word);
                        head_word = Some(bare.to_ascii_lowercase());
                    }
                }
                let p_cnt: usize = f
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| bad("p_cnt"))?;
                let id = synsets.len() as u32;
                for _ in 0..p_cnt {
                    let sym = f.next().ok_or_else(|| bad("pointer symbol"))?;
                    let off = f
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad("pointer offset"))?;
                    let tpos = f
                        .next()
                        .and_then(WnPos::from_letter)
                        .ok_or_else(|| bad("pointer pos"))?;
                    f.next(); // source/target
                    if let Some(symbol) = pointer_symbol(sym) {
                        pointers.push(RawPointer {
                            from: id,
                            symbol,
                            pos: tpos,
                            offset: off,
                        });
                    }
                }
                pos_offsets[i].push(offset);
                heads.push(head_word.unwrap_or_default());
                synsets.push(Synset {
                    pos,
                    head: 0,
                    gloss_start: gloss.0 as u32,
                    gloss_end: gloss.1 as u32,
                });
            }
        }
        let find_synset = |pos: WnPos, offset: u32| -> Option<u32> {
            let i = pos as usize;
            pos_offsets[i]
                .binary_search(&offset)
                .ok()
                .map(|k| pos_base[i] + k as u32)
        };

        // Lemmas and senses from the index files.
        let mut lemmas: Vec<String> = Vec::with_capacity(150_000);
        let mut lemma_ids: FastMap<String, u32> = FastMap::default();
        lemma_ids.reserve(150_000);
        let mut info: Vec<LemmaInfo> = Vec::with_capacity(150_000);
        let mut sense_pairs: Vec<(u32, u32)> = Vec::with_capacity(210_000);
        for pos in WnPos::ALL {
            let i = pos as usize;
            let file = format!("index.{}", pos.file());
            for (lineno, line) in index_texts[i].lines().enumerate() {
                if line.is_empty() || line.starts_with(' ') {
                    continue;
                }
                let bad = |what: &str| format_err(dir, &file, lineno + 1, what);
                let mut f = line.split_ascii_whitespace();
                let lemma = f.next().ok_or_else(|| bad("lemma"))?;
                f.next(); // pos
                let synset_cnt: usize = f
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| bad("synset_cnt"))?;
                let p_cnt: usize = f
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| bad("p_cnt"))?;
                for _ in 0..p_cnt {
                    f.next();
                }
                f.next(); // sense_cnt (same as synset_cnt)
                let tagged: u16 = f
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| bad("tagsense_cnt"))?;
                let id = match lemma_ids.get(lemma) {
                    Some(id) => *id,
                    None => {
                        let id = lemmas.len() as u32;
                        lemmas.push(lemma.to_string());
                        lemma_ids.insert(lemma.to_string(), id);
                        info.push(LemmaInfo::default());
                        id
                    }
                };
                let li = &mut info[id as usize];
                li.pos_mask |= pos.bit();
                li.senses[i] = synset_cnt.min(u16::MAX as usize) as u16;
                li.tagged[i] = tagged;
                for _ in 0..synset_cnt {
                    let off = f
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad("synset offset"))?;
                    let syn = find_synset(pos, off)
                        .ok_or_else(|| bad(&format!("unknown synset {off:08}")))?;
                    sense_pairs.push((id, syn));
                }
            }
        }
        for (syn, head) in synsets.iter_mut().zip(&heads) {
            syn.head = lemma_ids.get(head.as_str()).copied().unwrap_or(0);
        }

        // Lemma -> senses, in file order (noun, verb, adj, adv; each in sense order).
        let mut sense_start = vec![0u32; lemmas.len() + 1];
        for (l, _) in &sense_pairs {
            sense_start[*l as usize + 1] += 1;
        }
        for k in 0..lemmas.len() {
            sense_start[k + 1] += sense_start[k];
        }
        let mut fill = sense_start.clone();
        let mut senses = vec![0u32; sense_pairs.len()];
        for (l, s) in &sense_pairs {
            senses[fill[*l as usize] as usize] = *s;
            fill[*l as usize] += 1;
        }

        // Synset pairs: each stored once (inverse pointers folded onto the forward relation).
        let mut pairs: Vec<(u8, u32, u32)> = Vec::with_capacity(pointers.len());
        for p in &pointers {
            let Some(to) = find_synset(p.pos, p.offset) else {
                continue;
            };
            let (rel, forward) = decode_symbol(p.symbol);
            let (a, b) = if forward { (p.from, to) } else { (to, p.from) };
            let (a, b) = if is_symmetric(rel) && a > b {
                (b, a)
            } else {
                (a, b)
            };
            if a != b {
                pairs.push((rel as u8, a, b));
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let n = synsets.len();
        let mut link_start = vec![0u32; n + 1];
        for (_, a, b) in &pairs {
            link_start[*a as usize + 1] += 1;
            link_start[*b as usize + 1] += 1;
        }
        for (l, s) in &sense_pairs {
            let _ = l;
            link_start[*s as usize + 1] += 1;
        }
        for k in 0..n {
            link_start[k + 1] += link_start[k];
        }
        let mut fill = link_start.clone();
        let mut links = vec![
            Link {
                rel: 0,
                out: false,
                other: 0
            };
            link_start[n] as usize
        ];
        let mut put = |at: u32, link: Link| {
            links[fill[at as usize] as usize] = link;
            fill[at as usize] += 1;
        };
        for (rel, a, b) in &pairs {
            put(
                *a,
                Link {
                    rel: *rel,
                    out: true,
                    other: *b | SYNSET_BIT,
                },
            );
            put(
                *b,
                Link {
                    rel: *rel,
                    out: false,
                    other: *a | SYNSET_BIT,
                },
            );
        }
        for (l, s) in &sense_pairs {
            put(
                *s,
                Link {
                    rel: WnRel::Sense as u8,
                    out: false,
                    other: *l,
                },
            );
        }

        Ok(WordNet {
            dir: dir.to_path_buf(),
            lemmas,
            lemma_ids,
            info,
            sense_start,
            senses,
            synsets,
            link_start,
            links,
            texts,
            exceptions,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn synset_count(&self) -> usize {
        self.synsets.len()
    }

    pub fn lemma_count(&self) -> usize {
        self.lemmas.len()
    }

    pub(crate) fn lemma_id(&self, lemma: &str) -> Option<u32> {
        self.lemma_ids.get(lemma).copied()
    }

    /// Whether `lemma` has senses in `pos`.
    pub fn has(&self, lemma: &str, pos: WnPos) -> bool {
        self.lemma_id(lemma)
            .is_some_and(|id| self.info[id as usize].pos_mask & pos.bit() != 0)
    }

    pub(crate) fn info(&self, id: u32) -> LemmaInfo {
        self.info.get(id as usize).copied().unwrap_or_default()
    }

    pub(crate) fn senses(&self, lemma: u32) -> &[u32] {
        let l = lemma as usize;
        match (self.sense_start.get(l), self.sense_start.get(l + 1)) {
            (Some(a), Some(b)) => &self.senses[*a as usize..*b as usize],
            _ => &[],
        }
    }

    pub(crate) fn links(&self, synset: u32) -> &[Link] {
        let s = synset as usize;
        &self.links[self.link_start[s] as usize..self.link_start[s + 1] as usize]
    }

    /// The definition part of a synset's gloss (examples in quotes left out).
    pub(crate) fn definition(&self, synset: u32) -> &str {
        let s = &self.synsets[synset as usize];
        let text = &self.texts[s.pos as usize];
        let gloss = text
            .get(s.gloss_start as usize..s.gloss_end as usize)
            .unwrap_or("");
        gloss.split('"').next().unwrap_or("").trim()
    }

    /// A readable synset name, `beverage.n.01`: head word, part of speech, sense number.
    pub(crate) fn synset_name(&self, synset: u32) -> String {
        let s = &self.synsets[synset as usize];
        let head = self
            .lemmas
            .get(s.head as usize)
            .map(String::as_str)
            .unwrap_or("?");
        let rank = self
            .senses(s.head)
            .iter()
            .filter(|x| self.synsets[**x as usize].pos == s.pos)
            .position(|x| *x == synset)
            .map_or(0, |p| p + 1);
        format!("{head}.{}.{rank:02}", s.pos.letter())
    }

    /// WordNet's morphy: base forms of `word` that are lemmas in `pos`, the word itself first,
    /// then irregular forms from the exception list, then regular suffix rules.
    pub fn base_forms(&self, word: &str, pos: WnPos) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        let push = |w: String, out: &mut Vec<String>| {
            if self.has(&w, pos) && !out.contains(&w) {
                out.push(w);
            }
        };
        push(word.to_string(), &mut out);
        if let Some(forms) = self.exceptions[pos as usize].get(word) {
            for f in forms {
                push(f.clone(), &mut out);
            }
        }
        let rules: &[(&str, &str)] = match pos {
            WnPos::Noun => &[
                ("s", ""),
                ("ses", "s"),
                ("xes", "x"),
                ("zes", "z"),
                ("ches", "ch"),
                ("shes", "sh"),
                ("men", "man"),
                ("ies", "y"),
            ],
            WnPos::Verb => &[
                ("s", ""),
                ("ies", "y"),
                ("es", "e"),
                ("es", ""),
                ("ed", "e"),
                ("ed", ""),
                ("ing", "e"),
                ("ing", ""),
            ],
            WnPos::Adj => &[("er", ""), ("est", ""), ("er", "e"), ("est", "e")],
            WnPos::Adv => &[],
        };
        for (suffix, repl) in rules {
            if let Some(stem) = word.strip_suffix(suffix) {
                if !stem.is_empty() {
                    push(format!("{stem}{repl}"), &mut out);
                }
            }
        }
        // Doubled final consonant: "stopped" -> "stop", "hotter" -> "hot".
        for suffix in ["ed", "ing", "er", "est"] {
            if let Some(stem) = word.strip_suffix(suffix) {
                let b = stem.as_bytes();
                if b.len() >= 3 && b[b.len() - 1] == b[b.len() - 2] {
                    push(stem[..stem.len() - 1].to_string(), &mut out);
                }
            }
        }
        out
    }
}

/// Pointer symbols kept, as an internal code (see [`decode_symbol`]).
fn pointer_symbol(sym: &str) -> Option<u8> {
    Some(match sym {
        "@" | "@i" => 0,
        "~" | "~i" => 1,
        "&" | "$" => 2,
        "+" => 3,
        "!" => 4,
        "^" => 5,
        "=" => 6,
        "\\" => 7,
        "#m" | "#s" | "#p" => 8,
        "%m" | "%s" | "%p" => 9,
        "*" => 10,
        ">" => 11,
        _ => return None,
    })
}

/// The relation of a symbol code, and whether the pointer runs in the relation's direction.
fn decode_symbol(code: u8) -> (WnRel, bool) {
    match code {
        0 => (WnRel::Hypernym, true),
        1 => (WnRel::Hypernym, false),
        2 => (WnRel::SimilarTo, true),
        3 => (WnRel::Derivation, true),
        4 => (WnRel::Antonym, true),
        5 => (WnRel::AlsoSee, true),
        6 => (WnRel::Attribute, true),
        7 => (WnRel::Pertainym, true),
        8 => (WnRel::PartOf, true),
        9 => (WnRel::PartOf, false),
        10 => (WnRel::Entails, true),
        _ => (WnRel::Causes, true),
    }
}

fn is_symmetric(rel: WnRel) -> bool {
    matches!(
        rel,
        WnRel::SimilarTo | WnRel::Derivation | WnRel::Antonym | WnRel::AlsoSee | WnRel::Attribute
    )
}
