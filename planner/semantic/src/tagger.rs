//! Lingual perception (seed 7.2.2.1): tokenise, tag with Penn Treebank tags, lemmatise.
//!
//! The dictionary is WordNet itself (which parts of speech a word can be, and how often each
//! sense was seen in the tagged SemCor corpus) plus the closed-class list in [`crate::lexicon`].
//! A few context rules pick among a word's parts of speech:
//! - after `to` or a modal: verb (`to drink`, `can eat`);
//! - after a subject pronoun: verb (`I need`, `I want`);
//! - after a form of `be` or a linking verb: adjective (`is hot`, `am thirsty`);
//! - after a determiner or possessive: noun, or adjective when a noun follows (`a hot day`);
//! - after a content verb: noun (`eat bread`); after an adjective or verb, at the end or
//!   before a non-noun: adverb (`hot outside`);
//! - otherwise the part of speech with the most tagged senses (ties: noun, verb, adjective).

use crate::lexicon::{closed_class, is_copula};
use crate::wordnet::{WnPos, WordNet};

/// The word classes the skill choice listens to (seed: nouns, verbs, adjectives).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum WordClass {
    Noun,
    Verb,
    Adjective,
    Adverb,
    /// Closed-class words (pronouns, determiners, auxiliaries, light verbs, ...).
    Function,
}

/// One token with its tag and lemma.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TaggedWord {
    /// The token as written, lower case.
    pub text: String,
    /// Its base form (WordNet morphology), e.g. `thirstier` -> `thirsty`.
    pub lemma: String,
    /// Penn Treebank tag (NN, NNS, VB, VBD, VBG, VBN, VBP, VBZ, JJ, JJR, JJS, RB, PRP, DT, ...).
    pub tag: &'static str,
    pub class: WordClass,
    /// Whether WordNet knows the word (closed-class words count as known).
    pub known: bool,
}

impl TaggedWord {
    /// Nouns, verbs and adjectives: the words that are scored against the objects.
    pub fn is_content(&self) -> bool {
        matches!(
            self.class,
            WordClass::Noun | WordClass::Verb | WordClass::Adjective
        )
    }
}

/// Split into lower-case word tokens (letters, inner apostrophes and hyphens).
pub fn tokenize(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let chars: Vec<char> = text
        .chars()
        .map(|c| if c == '\u{2019}' { '\'' } else { c })
        .collect();
    for (i, &c) in chars.iter().enumerate() {
        let inner = (c == '\'' || c == '-')
            && !cur.is_empty()
            && chars.get(i + 1).is_some_and(|n| n.is_alphabetic());
        if c.is_alphabetic() || inner {
            cur.extend(c.to_lowercase());
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[derive(Debug, Clone)]
struct Candidate {
    pos: WnPos,
    lemma: String,
    prior: u32,
}

fn candidates(wn: &WordNet, word: &str) -> Vec<Candidate> {
    let mut out = Vec::new();
    for pos in WnPos::ALL {
        if let Some(lemma) = wn.base_forms(word, pos).into_iter().next() {
            let prior = wn.lemma_id(&lemma).map_or(0, |id| {
                let info = wn.info(id);
                // Tagged senses dominate; the sense count breaks ties among untagged words.
                u32::from(info.tagged[pos as usize]) * 100 + u32::from(info.senses[pos as usize])
            });
            out.push(Candidate { pos, lemma, prior });
        }
    }
    out
}

/// Tag an utterance.
pub fn tag(wn: &WordNet, text: &str) -> Vec<TaggedWord> {
    let mut tokens = tokenize(text);
    // Join two-word WordNet nouns (`hot dog`, `iced tea`) into one token.
    let mut i = 0;
    while i + 1 < tokens.len() {
        let joined = format!("{}_{}", tokens[i], tokens[i + 1]);
        if closed_class(&tokens[i]).is_none()
            && closed_class(&tokens[i + 1]).is_none()
            && !wn.base_forms(&joined, WnPos::Noun).is_empty()
        {
            tokens[i] = joined;
            tokens.remove(i + 1);
        }
        i += 1;
    }
    let cands: Vec<Vec<Candidate>> = tokens
        .iter()
        .map(|t| {
            if closed_class(t).is_some() {
                Vec::new()
            } else {
                candidates(wn, t)
            }
        })
        .collect();
    let mut out: Vec<TaggedWord> = Vec::with_capacity(tokens.len());
    for (i, token) in tokens.iter().enumerate() {
        if let Some(tag) = closed_class(token) {
            out.push(TaggedWord {
                text: token.clone(),
                lemma: token.clone(),
                tag,
                class: WordClass::Function,
                known: true,
            });
            continue;
        }
        let c = &cands[i];
        if c.is_empty() {
            out.push(TaggedWord {
                text: token.clone(),
                lemma: token.clone(),
                tag: "NN",
                class: WordClass::Noun,
                known: false,
            });
            continue;
        }
        let has = |p: WnPos| c.iter().find(|x| x.pos == p);
        let next_noun = cands
            .get(i + 1)
            .is_some_and(|n| n.iter().any(|x| x.pos == WnPos::Noun));
        let prev = out.last();
        let prev_tag = prev.map_or("", |p| p.tag);
        let prev_text = prev.map_or("", |p| p.text.as_str());
        let prev_class = prev.map(|p| p.class);
        let pick: Option<&Candidate> = if matches!(prev_tag, "TO" | "MD") {
            has(WnPos::Verb)
        } else if is_copula(prev_text) {
            has(WnPos::Adj).or_else(|| has(WnPos::Noun))
        } else if matches!(prev_text, "i" | "you" | "we" | "they" | "he" | "she") {
            has(WnPos::Verb)
        } else if matches!(prev_tag, "DT" | "PRP$") {
            if next_noun {
                has(WnPos::Adj).or_else(|| has(WnPos::Noun))
            } else {
                has(WnPos::Noun).or_else(|| has(WnPos::Adj))
            }
        } else if matches!(
            prev_class,
            Some(WordClass::Adjective) | Some(WordClass::Verb)
        ) && !next_noun
            && has(WnPos::Adv).is_some()
        {
            has(WnPos::Adv)
        } else if prev_class == Some(WordClass::Verb) {
            has(WnPos::Noun).or_else(|| has(WnPos::Adj))
        } else if i == 0
            && cands.get(1).is_some_and(|n| n.is_empty())
            && tokens
                .get(1)
                .is_some_and(|t| matches!(closed_class(t), Some("DT" | "PRP$" | "PRP")))
        {
            has(WnPos::Verb) // imperative: "make a sandwich", "give me tea"
        } else {
            None
        };
        let best = pick
            .or_else(|| c.iter().max_by_key(|x| (x.prior, std::cmp::Reverse(x.pos))))
            .unwrap_or(&c[0]);
        let inflected = best.lemma != *token;
        let (tag, class) = match best.pos {
            WnPos::Noun => (if inflected { "NNS" } else { "NN" }, WordClass::Noun),
            WnPos::Verb => (
                if matches!(prev_tag, "TO" | "MD") {
                    "VB"
                } else if token.ends_with("ing") && inflected {
                    "VBG"
                } else if inflected && token.ends_with('s') {
                    "VBZ"
                } else if inflected && is_copula(prev_text) {
                    "VBN"
                } else if inflected {
                    "VBD"
                } else {
                    "VBP"
                },
                WordClass::Verb,
            ),
            WnPos::Adj => (
                if inflected && token.ends_with("est") {
                    "JJS"
                } else if inflected && token.ends_with("er") {
                    "JJR"
                } else {
                    "JJ"
                },
                WordClass::Adjective,
            ),
            WnPos::Adv => ("RB", WordClass::Adverb),
        };
        out.push(TaggedWord {
            text: token.clone(),
            lemma: best.lemma.clone(),
            tag,
            class,
            known: true,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::tokenize;

    #[test]
    fn tokenizes_words_and_contractions() {
        assert_eq!(
            tokenize("It is hot, outside!"),
            vec!["it", "is", "hot", "outside"]
        );
        assert_eq!(
            tokenize("I\u{2019}m thirsty -- really"),
            vec!["i'm", "thirsty", "really"]
        );
        assert_eq!(tokenize("  "), Vec::<String>::new());
    }
}
