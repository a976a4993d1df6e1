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

/// Say things to people and hear their answers.
pub trait Speech: Send + Sync {
    fn say(&self, text: &str) -> Result<(), HalError>;
    /// The next utterance heard within `timeout`, or `None` if nobody spoke.
    fn listen(&self, timeout: Duration) -> Result<Option<Utterance>, HalError>;
}
