use serde::{Deserialize, Serialize};
use teamtree_tree::NodeId;

/// An agent's name, unique in a team ("robot1", "human1"). Ordered by name: the claim
/// tie-break prefers the smaller id.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct AgentId(pub String);

impl AgentId {
    pub fn new(s: &str) -> AgentId {
        AgentId(s.to_string())
    }
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Display for AgentId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum AgentKind {
    /// Runs the claim protocol and acknowledges claims.
    Robot,
    /// Observed, not asked: its state comes from the intent system and it never acknowledges.
    Human,
}

/// A robot's bid for a behavior. `seq` is the sequence number of the first message that carried
/// it: a peer has seen the claim once it has seen that message or a later one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Claim {
    pub node: NodeId,
    pub potential: f64,
    pub seq: u64,
}

/// Which of two claims on conflicting behaviors wins: higher activation potential, then the
/// smaller agent id. Every agent computes the same answer from the same two claims.
pub fn claim_beats(a: (&AgentId, &Claim), b: (&AgentId, &Claim)) -> bool {
    match a.1.potential.total_cmp(&b.1.potential) {
        std::cmp::Ordering::Greater => true,
        std::cmp::Ordering::Less => false,
        std::cmp::Ordering::Equal => a.0 < b.0,
    }
}

/// The state one agent publishes about itself, whole, every time: peers keep only the newest
/// by `seq`, and the done set only grows, so lost, repeated or reordered messages are harmless.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeerMessage {
    pub from: AgentId,
    pub kind: AgentKind,
    /// [`teamtree_tree::FlatTree::hash`]: messages about another tree are refused.
    pub tree_hash: u64,
    pub seq: u64,
    /// Sender's clock, nanoseconds.
    pub stamp: u64,
    /// Highest `seq` received from each peer: the acknowledgement of their claims.
    pub seen: Vec<(AgentId, u64)>,
    pub claim: Option<Claim>,
    pub working: Option<NodeId>,
    /// Done behaviors as a bit set over the tree's behavior list (bit i = `behaviors[i]`),
    /// everything the sender knows to be done (its own work and what it heard).
    pub done: Vec<u64>,
    /// SKILL choices the sender knows: (SKILL node, chosen child index).
    pub skills: Vec<(NodeId, u32)>,
}

impl PeerMessage {
    pub fn seen_of(&self, agent: &AgentId) -> u64 {
        self.seen
            .iter()
            .find(|(a, _)| a == agent)
            .map(|(_, s)| *s)
            .unwrap_or(0)
    }
}

/// A fixed-size bit set.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct BitSet {
    words: Vec<u64>,
}

impl BitSet {
    pub fn new(len: usize) -> BitSet {
        BitSet {
            words: vec![0; len.div_ceil(64)],
        }
    }
    pub fn get(&self, i: usize) -> bool {
        self.words
            .get(i / 64)
            .is_some_and(|w| w >> (i % 64) & 1 == 1)
    }
    pub fn set(&mut self, i: usize) -> bool {
        let Some(w) = self.words.get_mut(i / 64) else {
            return false;
        };
        let was = *w >> (i % 64) & 1 == 1;
        *w |= 1 << (i % 64);
        !was
    }
    /// OR in `other`; true when a bit changed. Extra words in `other` are ignored.
    pub fn union_words(&mut self, other: &[u64]) -> bool {
        let mut changed = false;
        for (w, o) in self.words.iter_mut().zip(other) {
            let n = *w | *o;
            changed |= n != *w;
            *w = n;
        }
        changed
    }
    pub fn words(&self) -> &[u64] {
        &self.words
    }
    pub fn count(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }
}
