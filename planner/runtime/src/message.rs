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
    /// A voter without an arm (`teamtree agent --witness`, e.g. on the lab PC): it grants
    /// claims like a robot and never claims or works, so two robots have a majority on a split.
    Witness,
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

/// What one voter has granted: `holder` (in its process start `incarnation`) may work on
/// `node` as far as this voter is concerned. A voter grants at most one of any set of
/// conflicting claims at a time (PROTOCOL.md).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Grant {
    pub holder: AgentId,
    pub incarnation: u64,
    pub node: NodeId,
    /// The claim granted (its `seq`), or 0 for work the voter saw under way: a claim made
    /// again is a new request, not the old grant.
    pub seq: u64,
}

/// The newest message received from one peer: its name, its process start and its `seq`.
/// It acknowledges that peer's claims, and tells the peer when this agent last heard it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Seen {
    pub agent: AgentId,
    pub incarnation: u64,
    pub seq: u64,
}

/// The state one agent publishes about itself, whole, every time: peers keep only the newest
/// by (`incarnation`, `seq`), and the done set only grows, so lost, repeated or reordered
/// messages are harmless.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeerMessage {
    pub from: AgentId,
    pub kind: AgentKind,
    /// [`teamtree_tree::FlatTree::hash`]: messages about another tree are refused.
    pub tree_hash: u64,
    /// Which start of the sender's process this is (grows with every restart): a restarted
    /// agent's messages replace its old ones whatever their `seq`, and acknowledgements of its
    /// old messages do not count for its new claims.
    pub incarnation: u64,
    pub seq: u64,
    /// Sender's clock, nanoseconds.
    pub stamp: u64,
    /// The newest message received from each peer.
    pub seen: Vec<Seen>,
    pub claim: Option<Claim>,
    pub working: Option<NodeId>,
    /// Done behaviors as a bit set over the tree's behavior list (bit i = `behaviors[i]`),
    /// everything the sender knows to be done (its own work and what it heard).
    pub done: Vec<u64>,
    /// SKILL choices the sender knows: (SKILL node, chosen child index).
    pub skills: Vec<(NodeId, u32)>,
    /// The claims this agent grants as a voter (robots and witnesses; people grant nothing).
    pub grants: Vec<Grant>,
    /// What this robot expects each behavior it can do to take it, seconds (its plan, for
    /// teammates choosing by expected finish times); a behavior missing from a non-empty
    /// plan is one it cannot do. Empty: nothing told.
    pub plan: Vec<(NodeId, f64)>,
}

impl PeerMessage {
    /// The highest `seq` of `agent`'s incarnation `incarnation` this message has seen (0: none).
    pub fn seen_of(&self, agent: &AgentId, incarnation: u64) -> u64 {
        self.seen
            .iter()
            .find(|s| &s.agent == agent && s.incarnation == incarnation)
            .map(|s| s.seq)
            .unwrap_or(0)
    }

    /// Whether this message grants `holder` (incarnation `incarnation`) the behavior `node`
    /// for its claim `seq` (or for its work on it, when `working`).
    pub fn grants_to(
        &self,
        holder: &AgentId,
        incarnation: u64,
        node: NodeId,
        seq: u64,
        working: bool,
    ) -> bool {
        self.grants.iter().any(|g| {
            &g.holder == holder
                && g.incarnation == incarnation
                && g.node == node
                && (g.seq == seq || working && g.seq == 0)
        })
    }

    /// Newer than `other` from the same sender: a later incarnation, or a later `seq` in it.
    pub fn newer_than(&self, other: &PeerMessage) -> bool {
        (self.incarnation, self.seq) > (other.incarnation, other.seq)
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
