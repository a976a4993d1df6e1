//! The sentence-embedding score (the seed's optional third score, 7.2.3.1): a request and each
//! skill's texts ([`crate::Skill::texts`]: name, description, words, example requests) become
//! unit vectors; a skill scores the cosine of its nearest text. The model is behind the
//! [`Embedder`] trait so this crate stays light; `teamtree-embed` implements it with
//! all-MiniLM-L6-v2 on candle.

use crate::error::{Result, SemanticError};
use crate::skills::SkillSet;

/// Turns a text into a vector; vectors of one embedder are compared by cosine.
pub trait Embedder {
    /// The embedding of `text`.
    fn embed(&self, text: &str) -> std::result::Result<Vec<f32>, EmbedFailure>;
    /// What the model is, for reports ("all-MiniLM-L6-v2").
    fn model(&self) -> &str;
}

/// Why an embedder failed (the model's own error as the source).
pub type EmbedFailure = Box<dyn std::error::Error + Send + Sync>;

/// The cosine of two vectors (0 when either is zero or their lengths differ).
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    if a.len() != b.len() {
        return 0.0;
    }
    let dot: f32 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let na: f32 = a.iter().map(|x| x * x).sum::<f32>().sqrt();
    let nb: f32 = b.iter().map(|x| x * x).sum::<f32>().sqrt();
    if na == 0.0 || nb == 0.0 {
        0.0
    } else {
        dot / (na * nb)
    }
}

/// A skill's best match for a request.
#[derive(Debug, Clone, PartialEq)]
pub struct Nearest {
    pub score: f32,
    /// The skill's text that is nearest.
    pub text: String,
}

/// Every skill's texts, embedded once when the skills are loaded.
#[derive(Debug, Clone)]
pub struct SkillIndex {
    skills: Vec<Vec<(String, Vec<f32>)>>,
    model: String,
}

fn failed(model: &str, text: &str, source: EmbedFailure) -> SemanticError {
    SemanticError::Embedding {
        model: model.to_string(),
        text: text.to_string(),
        source,
    }
}

impl SkillIndex {
    /// Embed the texts of every skill in `skills`.
    pub fn new(skills: &SkillSet, embedder: &dyn Embedder) -> Result<SkillIndex> {
        let mut out = Vec::with_capacity(skills.skills.len());
        for s in &skills.skills {
            let mut texts = Vec::new();
            for t in s.texts() {
                let v = embedder
                    .embed(&t)
                    .map_err(|e| failed(embedder.model(), &t, e))?;
                texts.push((t, v));
            }
            out.push(texts);
        }
        Ok(SkillIndex {
            skills: out,
            model: embedder.model().to_string(),
        })
    }

    /// Embed a request with the index's embedder.
    pub fn embed_request(&self, embedder: &dyn Embedder, request: &str) -> Result<Vec<f32>> {
        embedder
            .embed(request)
            .map_err(|e| failed(&self.model, request, e))
    }

    /// Each skill's nearest text to `request` (an embedding); texts equal to `leave_out` are
    /// skipped (to score a skill's own example as if it were new).
    pub fn nearest(&self, request: &[f32], leave_out: Option<&str>) -> Vec<Nearest> {
        self.skills
            .iter()
            .map(|texts| {
                texts
                    .iter()
                    .filter(|(t, _)| Some(t.as_str()) != leave_out)
                    .map(|(t, v)| Nearest {
                        score: cosine(request, v),
                        text: t.clone(),
                    })
                    .fold(None, |best: Option<Nearest>, n| match best {
                        Some(b) if b.score >= n.score => Some(b),
                        _ => Some(n),
                    })
                    .unwrap_or(Nearest {
                        score: 0.0,
                        text: String::new(),
                    })
            })
            .collect()
    }

    pub fn model(&self) -> &str {
        &self.model
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bag-of-letters embedder: enough to check the bookkeeping.
    struct Letters;
    impl Embedder for Letters {
        fn embed(&self, text: &str) -> std::result::Result<Vec<f32>, EmbedFailure> {
            if text.contains('!') {
                return Err("no exclamations".into());
            }
            let mut v = vec![0.0; 26];
            for c in text.to_lowercase().bytes().filter(u8::is_ascii_lowercase) {
                v[(c - b'a') as usize] += 1.0;
            }
            Ok(v)
        }
        fn model(&self) -> &str {
            "letters"
        }
    }

    fn skills(extra: &str) -> SkillSet {
        let text = format!(
            "skills:\n  - name: tea making\n    examples: [\"tea please\"{extra}]\n    tree: \"((Place Cup)THEN(Place Tea))\"\n  - name: bread\n    tree: \"(Place Bread)\"\n"
        );
        match SkillSet::from_yaml(&text, "test") {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn nearest_text_per_skill_and_leave_one_out() {
        let set = skills("");
        let index = match SkillIndex::new(&set, &Letters) {
            Ok(i) => i,
            Err(e) => panic!("{e}"),
        };
        let request = match Letters.embed("tea please") {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        };
        let near = index.nearest(&request, None);
        assert_eq!(near.len(), 2);
        assert_eq!(near[0].text, "tea please");
        assert!((near[0].score - 1.0).abs() < 1e-6);
        assert!(near[1].score < near[0].score);
        let without = index.nearest(&request, Some("tea please"));
        assert_eq!(without[0].text, "tea making");
    }

    #[test]
    fn a_failing_embedder_names_the_text() {
        let err = SkillIndex::new(&skills(", \"tea!\""), &Letters)
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            err.as_deref(),
            Some("letters could not embed \"tea!\": no exclamations")
        );
        assert_eq!(cosine(&[1.0, 0.0], &[0.0, 0.0]), 0.0);
        assert_eq!(cosine(&[1.0], &[1.0, 0.0]), 0.0);
    }
}
