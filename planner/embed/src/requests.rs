//! Labelled request files (planner/semantic/tests/data/*_requests.yaml) and scoring a skill
//! chooser on them: accuracy per method and time per request.

use std::path::Path;
use std::time::{Duration, Instant};

use serde::Deserialize;
use teamtree_semantic::{
    choose, Method, Selection, SemanticError, SemanticMemory, SkillIndex, SkillSet,
};

use crate::MiniLm;

/// One labelled request; `skill` is a skill's name or `none`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Request {
    pub say: String,
    pub skill: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RequestsFile {
    requests: Vec<Request>,
}

/// Read a requests file.
pub fn load_requests(path: &Path) -> Result<Vec<Request>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let file: RequestsFile =
        serde_saphyr::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(file.requests)
}

/// What a chooser answered for one request.
#[derive(Debug, Clone)]
pub struct Answer {
    pub request: Request,
    /// The chosen skill's name, or `none`.
    pub got: String,
    pub took: Duration,
}

impl Answer {
    pub fn correct(&self) -> bool {
        self.got == self.request.skill
    }
}

/// Choose a skill for every request with every object of every skill on the table.
pub fn answer_all(
    memory: &SemanticMemory,
    skills: &SkillSet,
    model: &MiniLm,
    index: &SkillIndex,
    method: Method,
    requests: &[Request],
) -> Result<Vec<Answer>, SemanticError> {
    answer_with(
        memory,
        skills,
        &Selection::with_embedding(method, model, index),
        requests,
    )
}

/// [`answer_all`] with a chosen [`Selection`] (to try weights and thresholds).
pub fn answer_with(
    memory: &SemanticMemory,
    skills: &SkillSet,
    selection: &Selection,
    requests: &[Request],
) -> Result<Vec<Answer>, SemanticError> {
    let objects = skills.objects();
    let mut out = Vec::new();
    for r in requests {
        let start = Instant::now();
        let got = match choose(memory, skills, &r.say, &objects, selection) {
            Ok(c) => skills.skills[c.skill].name.clone(),
            Err(
                SemanticError::NoSkillFits { .. }
                | SemanticError::NoRelation { .. }
                | SemanticError::NoKnownWord { .. },
            ) => "none".to_string(),
            Err(e) => return Err(e),
        };
        out.push(Answer {
            request: r.clone(),
            got,
            took: start.elapsed(),
        });
    }
    Ok(out)
}
