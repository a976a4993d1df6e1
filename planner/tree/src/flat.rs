use crate::model::{Behavior, Goal, Node, NodeKind};

/// Index of a node in a [`FlatTree`]: its position in pre-order. Every agent that holds the
/// same tree numbers it the same way, so peers can name nodes by id.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct NodeId(pub u32);

impl NodeId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum FlatKind {
    Goal(Goal),
    Behavior(Behavior),
}

#[derive(Debug, Clone, PartialEq)]
pub struct FlatNode {
    pub kind: FlatKind,
    pub parent: Option<NodeId>,
    pub children: Vec<NodeId>,
    /// Position among the parent's children.
    pub child_index: usize,
    pub depth: usize,
}

impl FlatNode {
    pub fn behavior(&self) -> Option<&Behavior> {
        match &self.kind {
            FlatKind::Behavior(b) => Some(b),
            FlatKind::Goal(_) => None,
        }
    }
    pub fn goal(&self) -> Option<Goal> {
        match &self.kind {
            FlatKind::Goal(g) => Some(*g),
            FlatKind::Behavior(_) => None,
        }
    }
}

/// A tree laid out in pre-order for the runtime: parents before children, ids are indices.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatTree {
    pub nodes: Vec<FlatNode>,
    /// Behavior leaves in left-to-right order.
    pub behaviors: Vec<NodeId>,
    /// FNV-1a of the canonical notation: peers with different trees refuse each other.
    pub hash: u64,
    pub canonical: String,
}

impl FlatTree {
    pub fn new(root: &Node) -> FlatTree {
        let mut t = FlatTree {
            nodes: Vec::with_capacity(root.count_nodes()),
            behaviors: Vec::new(),
            hash: 0,
            canonical: root.to_string(),
        };
        t.push(root, None, 0, 0);
        t.hash = fnv1a(t.canonical.as_bytes());
        t
    }

    fn push(
        &mut self,
        n: &Node,
        parent: Option<NodeId>,
        child_index: usize,
        depth: usize,
    ) -> NodeId {
        let id = NodeId(self.nodes.len() as u32);
        let kind = match &n.kind {
            NodeKind::Goal { goal, .. } => FlatKind::Goal(*goal),
            NodeKind::Behavior(b) => {
                self.behaviors.push(id);
                FlatKind::Behavior(b.clone())
            }
        };
        self.nodes.push(FlatNode {
            kind,
            parent,
            children: Vec::new(),
            child_index,
            depth,
        });
        for (i, c) in n.children().iter().enumerate() {
            let cid = self.push(c, Some(id), i, depth + 1);
            self.nodes[id.index()].children.push(cid);
        }
        id
    }

    pub fn root(&self) -> NodeId {
        NodeId(0)
    }

    pub fn node(&self, id: NodeId) -> &FlatNode {
        &self.nodes[id.index()]
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The behavior on `object`, if any (the first, when SKILL alternatives share it).
    pub fn find_object(&self, object: &str) -> Option<NodeId> {
        self.behaviors
            .iter()
            .copied()
            .find(|b| self.node(*b).behavior().is_some_and(|x| x.object == object))
    }

    /// "PLACE cup" for a behavior, "THEN#3" for a goal.
    pub fn label(&self, id: NodeId) -> String {
        match &self.node(id).kind {
            FlatKind::Behavior(b) => b.to_string(),
            FlatKind::Goal(g) => format!("{g}#{}", id.0),
        }
    }

    /// Rebuild the tree from the flat form.
    pub fn to_node(&self, id: NodeId) -> Node {
        let n = self.node(id);
        match &n.kind {
            FlatKind::Behavior(b) => Node::behavior(b.action, &b.object),
            FlatKind::Goal(g) => {
                Node::goal(*g, n.children.iter().map(|c| self.to_node(*c)).collect())
            }
        }
    }
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x100000001b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preorder_ids_parents_and_round_trip() {
        let t = crate::parse("((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))").expect("valid");
        let f = FlatTree::new(&t);
        assert_eq!(f.len(), 5);
        assert_eq!(f.behaviors, vec![NodeId(1), NodeId(3), NodeId(4)]);
        assert_eq!(f.node(NodeId(3)).parent, Some(NodeId(2)));
        assert_eq!(f.node(NodeId(4)).child_index, 1);
        assert_eq!(f.label(NodeId(3)), "PLACE tea");
        assert_eq!(f.find_object("sugar"), Some(NodeId(4)));
        assert_eq!(f.to_node(f.root()), t);
        let g = FlatTree::new(
            &crate::parse("((PLACE cup)THEN((PLACE tea)OR(PLACE sugar)))").expect("valid"),
        );
        assert_ne!(f.hash, g.hash);
    }
}
