/// Everything the intent, dialogue and fault code can reject.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntentError {
    #[error("object #{index} has an empty name")]
    EmptyObjectName { index: usize },
    #[error("object '{object}' is listed twice (#{first} and #{second})")]
    DuplicateObject {
        object: String,
        first: usize,
        second: usize,
    },
    #[error("{what} has a non-finite coordinate: {value:?}")]
    NonFinite { what: String, value: [f64; 3] },
    #[error("unknown object '{object}' (known: {known})")]
    UnknownObject { object: String, known: String },
    #[error("intent config: {field} = {value} is invalid: {reason}")]
    BadConfig {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("phrase '{name}' needs the placeholder {placeholder}: \"{text}\"")]
    BadPhrase {
        name: &'static str,
        placeholder: &'static str,
        text: String,
    },
    #[error("dialogue is {state}, cannot {action}")]
    DialogueState {
        state: &'static str,
        action: &'static str,
    },
}
