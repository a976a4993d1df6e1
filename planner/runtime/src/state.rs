use serde::Serialize;

/// The per-node state of the seed's architecture (3.1, 3.2), as one agent sees it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct NodeState {
    /// From the parent: the priority of finishing this node now (0 = not wanted yet).
    pub activation_level: f64,
    /// To the parent: how well this agent can do it (max over the active children).
    pub activation_potential: f64,
    /// This agent is working on it (behaviors) or on something below it (goals).
    pub active: bool,
    pub done: bool,
    /// Some peer is working on it (or below it).
    pub peer_active: bool,
    /// Done by a peer (as far as this agent has heard).
    pub peer_done: bool,
}

/// The four states a timing diagram shows for a behavior (seed Fig. 4.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Timeline {
    Inactive,
    /// Eligible: its constraints allow it now and nobody else is on it.
    Active,
    Working,
    Done,
}

impl Timeline {
    pub fn name(self) -> &'static str {
        match self {
            Timeline::Inactive => "inactive",
            Timeline::Active => "active",
            Timeline::Working => "working",
            Timeline::Done => "done",
        }
    }
}
