//! Reading a person's spoken or typed reply as yes, no or not understood, and where replies
//! come from.

use std::collections::VecDeque;

use serde::Serialize;

/// A reply as the dialogue understood it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Answer {
    Yes,
    No,
    Unrecognised,
}

/// The words that count as yes and no. A reply is yes when it contains a yes word and no no
/// word (whole words, any case, punctuation ignored), and the other way round; anything else —
/// neither, or both ("yes no") — is unrecognised.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnswerWords {
    pub yes: Vec<String>,
    pub no: Vec<String>,
}

impl Default for AnswerWords {
    fn default() -> AnswerWords {
        let w = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
        AnswerWords {
            yes: w(&["yes", "yeah", "yep", "sure", "ok", "okay", "go"]),
            no: w(&["no", "nope", "don't", "dont", "not", "stop", "mine"]),
        }
    }
}

impl AnswerWords {
    pub fn classify(&self, reply: &str) -> Answer {
        let lower = reply.to_lowercase();
        let words: Vec<&str> = lower
            .split(|c: char| !(c.is_alphanumeric() || c == '\''))
            .filter(|w| !w.is_empty())
            .collect();
        let has = |list: &[String]| words.iter().any(|w| list.iter().any(|l| l == w));
        match (has(&self.yes), has(&self.no)) {
            (true, false) => Answer::Yes,
            (false, true) => Answer::No,
            _ => Answer::Unrecognised,
        }
    }
}

/// Where a person's replies come from: speech recognition, a terminal, a script.
pub trait AnswerSource {
    /// The reply to `question`, if one has arrived; `None` while the person has not answered.
    fn poll(&mut self, question: &str) -> Option<String>;
}

/// Replies given in advance, one per question, in order (tests, scripted demos).
#[derive(Debug, Clone, Default)]
pub struct ScriptedAnswers {
    replies: VecDeque<String>,
    /// Every question this source was polled with, in order (a re-poll appears again).
    pub asked: Vec<String>,
}

impl ScriptedAnswers {
    pub fn new<I, S>(replies: I) -> ScriptedAnswers
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        ScriptedAnswers {
            replies: replies.into_iter().map(Into::into).collect(),
            asked: Vec::new(),
        }
    }

    pub fn remaining(&self) -> usize {
        self.replies.len()
    }
}

impl AnswerSource for ScriptedAnswers {
    fn poll(&mut self, question: &str) -> Option<String> {
        self.asked.push(question.to_string());
        self.replies.pop_front()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replies_are_classified_by_whole_words() {
        let w = AnswerWords::default();
        assert_eq!(w.classify("Yes."), Answer::Yes);
        assert_eq!(w.classify("yeah, go ahead"), Answer::Yes);
        assert_eq!(w.classify("No!"), Answer::No);
        assert_eq!(w.classify("don't, it's mine"), Answer::No);
        // "nothing" contains "no" but is not the word "no".
        assert_eq!(w.classify("nothing"), Answer::Unrecognised);
        assert_eq!(w.classify("yes no"), Answer::Unrecognised);
        assert_eq!(w.classify(""), Answer::Unrecognised);
    }
}
