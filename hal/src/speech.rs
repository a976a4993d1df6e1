use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::{HalError, Time};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Utterance {
    pub stamp: Time,
    pub text: String,
    /// Recogniser confidence 0..1; 1 for typed text.
    pub confidence: f64,
}

/// What a speech recogniser listens for: the answers people give the robot's yes/no
/// questions (a grammar keeps a recogniser from hearing anything else).
pub const ANSWER_WORDS: &[&str] = &[
    "yes",
    "no",
    "yes please",
    "no thanks",
    "okay",
    "sure",
    "nope",
    "yeah",
];

/// [`ANSWER_WORDS`] as a JSGF grammar (pocketsphinx's `-jsgf`).
pub fn answer_grammar() -> String {
    format!(
        "#JSGF V1.0;\ngrammar answers;\npublic <answer> = {};\n",
        ANSWER_WORDS.join(" | ")
    )
}

/// Say things to people and hear their answers.
pub trait Speech: Send + Sync {
    fn say(&self, text: &str) -> Result<(), HalError>;
    /// The next utterance heard within `timeout`, or `None` if nobody spoke.
    fn listen(&self, timeout: Duration) -> Result<Option<Utterance>, HalError>;
}
