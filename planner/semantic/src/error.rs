use std::path::PathBuf;

/// Everything that can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
pub enum SemanticError {
    #[error(
        "WordNet 3.0 not found in {dir} (missing {file}); install it with `apt-get install wordnet-base` \
         or point the WordNet path at a directory holding index.* and data.* files"
    )]
    WordNetMissing { dir: PathBuf, file: String },
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}:{line}: malformed WordNet entry: {what}")]
    WordNetFormat {
        path: PathBuf,
        line: usize,
        what: String,
    },
    #[error("{source_name}:{line}: {what} (expected `concept -> relation -> concept`)")]
    Commonsense {
        source_name: String,
        line: usize,
        what: String,
    },
    #[error("{source_name}: {what}")]
    SkillsFile { source_name: String, what: String },
    #[error("{source_name}: skill '{skill}': {source}")]
    SkillTree {
        source_name: String,
        skill: String,
        #[source]
        source: teamtree_tree::TreeError,
    },
    #[error("no word of \"{utterance}\" is known (tagged: {tagged}); try naming what you want")]
    NoKnownWord { utterance: String, tagged: String },
    #[error("nothing on the table ({present}) relates to \"{utterance}\" (words: {words})")]
    NoRelation {
        utterance: String,
        words: String,
        present: String,
    },
    #[error(
        "{best} fits \"{utterance}\" best but cannot run without {missing}; {fallback} scores too low ({score:.5} < {floor:.5})"
    )]
    BestSkillLacks {
        utterance: String,
        best: String,
        missing: String,
        fallback: String,
        score: f64,
        floor: f64,
    },
    #[error("no skill can run with the objects on the table ({present}): {missing}")]
    NoSkillAvailable { present: String, missing: String },
    #[error("{model} could not embed \"{text}\": {source}")]
    Embedding {
        model: String,
        text: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error(
        "no skill fits \"{utterance}\": the nearest is {best} (\"{nearest}\", similarity {score:.2} < {threshold:.2})"
    )]
    NoSkillFits {
        utterance: String,
        best: String,
        nearest: String,
        score: f32,
        threshold: f32,
    },
}

pub type Result<T> = std::result::Result<T, SemanticError>;
