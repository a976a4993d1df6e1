use std::fmt;

use crate::Pos;

/// Goal-node constraints (seed 3.1, 3.4, 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Goal {
    /// Children in order.
    Then,
    /// All children, any order.
    And,
    /// Exactly one child.
    Or,
    /// Children concurrently; a HOLD child holds until its siblings finish.
    While,
    /// One child chosen at run time by the semantic module.
    Skill,
}

impl Goal {
    pub const ALL: [Goal; 5] = [Goal::Then, Goal::And, Goal::Or, Goal::While, Goal::Skill];

    pub fn keyword(self) -> &'static str {
        match self {
            Goal::Then => "THEN",
            Goal::And => "AND",
            Goal::Or => "OR",
            Goal::While => "WHILE",
            Goal::Skill => "SKILL",
        }
    }

    pub fn from_keyword(word: &str) -> Option<Goal> {
        Goal::ALL
            .into_iter()
            .find(|g| g.keyword().eq_ignore_ascii_case(word))
    }

    /// Fewest children that make sense: a SKILL may offer a single skill.
    pub fn min_children(self) -> usize {
        match self {
            Goal::Skill => 1,
            _ => 2,
        }
    }
}

impl fmt::Display for Goal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.keyword())
    }
}

/// What a behavior leaf does to its object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Action {
    /// Pick the object and place it at its target (the seed's PLACE).
    Place,
    Pick,
    PickAndPlace,
    /// Hold the object still while the siblings of the enclosing WHILE finish.
    Hold,
    Pour,
    Handover,
}

impl Action {
    pub const ALL: [Action; 6] = [
        Action::Place,
        Action::Pick,
        Action::PickAndPlace,
        Action::Hold,
        Action::Pour,
        Action::Handover,
    ];

    pub fn keyword(self) -> &'static str {
        match self {
            Action::Place => "PLACE",
            Action::Pick => "PICK",
            Action::PickAndPlace => "PICK_AND_PLACE",
            Action::Hold => "HOLD",
            Action::Pour => "POUR",
            Action::Handover => "HANDOVER",
        }
    }

    pub fn from_keyword(word: &str) -> Option<Action> {
        Action::ALL
            .into_iter()
            .find(|a| a.keyword().eq_ignore_ascii_case(word))
    }

    pub fn known() -> String {
        Action::ALL.map(Action::keyword).join(", ")
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.keyword())
    }
}

/// A leaf: an action on one object, e.g. `PLACE cup`. Object names are lower case.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Behavior {
    pub action: Action,
    pub object: String,
}

impl fmt::Display for Behavior {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.action, self.object)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum NodeKind {
    Goal { goal: Goal, children: Vec<Node> },
    Behavior(Behavior),
}

/// A task tree node. `pos` is where it was read from (1:1 for trees built in code) and takes
/// no part in equality.
#[derive(Debug, Clone)]
pub struct Node {
    pub kind: NodeKind,
    pub pos: Pos,
}

impl PartialEq for Node {
    fn eq(&self, other: &Node) -> bool {
        self.kind == other.kind
    }
}

const ORIGIN: Pos = Pos { line: 1, col: 1 };

impl Node {
    pub fn goal(goal: Goal, children: Vec<Node>) -> Node {
        Node {
            kind: NodeKind::Goal { goal, children },
            pos: ORIGIN,
        }
    }

    pub fn behavior(action: Action, object: &str) -> Node {
        Node {
            kind: NodeKind::Behavior(Behavior {
                action,
                object: object.to_ascii_lowercase(),
            }),
            pos: ORIGIN,
        }
    }

    pub fn place(object: &str) -> Node {
        Node::behavior(Action::Place, object)
    }

    pub fn children(&self) -> &[Node] {
        match &self.kind {
            NodeKind::Goal { children, .. } => children,
            NodeKind::Behavior(_) => &[],
        }
    }

    pub fn as_behavior(&self) -> Option<&Behavior> {
        match &self.kind {
            NodeKind::Behavior(b) => Some(b),
            NodeKind::Goal { .. } => None,
        }
    }

    pub fn as_goal(&self) -> Option<Goal> {
        match &self.kind {
            NodeKind::Goal { goal, .. } => Some(*goal),
            NodeKind::Behavior(_) => None,
        }
    }

    /// All behaviors, left to right.
    pub fn behaviors(&self) -> Vec<&Behavior> {
        let mut out = Vec::new();
        self.visit(&mut |n| {
            if let Some(b) = n.as_behavior() {
                out.push(b);
            }
        });
        out
    }

    pub fn visit<'a>(&'a self, f: &mut impl FnMut(&'a Node)) {
        f(self);
        for c in self.children() {
            c.visit(f);
        }
    }

    pub fn count_nodes(&self) -> usize {
        1 + self.children().iter().map(Node::count_nodes).sum::<usize>()
    }

    pub fn depth(&self) -> usize {
        1 + self.children().iter().map(Node::depth).max().unwrap_or(0)
    }

    /// One line: behaviors, goal nodes by kind, depth.
    pub fn summary(&self) -> String {
        let mut counts = std::collections::BTreeMap::new();
        self.visit(&mut |n| {
            if let Some(g) = n.as_goal() {
                *counts.entry(g).or_insert(0usize) += 1;
            }
        });
        let goals: Vec<String> = counts.iter().map(|(g, n)| format!("{n} {g}")).collect();
        let b = self.behaviors().len();
        format!(
            "{b} behavior{}, {} goal node{} ({}), depth {}",
            if b == 1 { "" } else { "s" },
            counts.values().sum::<usize>(),
            if counts.values().sum::<usize>() == 1 {
                ""
            } else {
                "s"
            },
            if goals.is_empty() {
                "none".to_string()
            } else {
                goals.join(", ")
            },
            self.depth()
        )
    }
}

/// The canonical notation: infix, keywords upper case, no spaces around operators, e.g.
/// `((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))`. A goal with one child (a SKILL offering
/// one skill) prints in prefix form `(SKILL(PLACE cup))`.
impl fmt::Display for Node {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            NodeKind::Behavior(b) => write!(f, "({b})"),
            NodeKind::Goal { goal, children } if children.len() == 1 => {
                write!(f, "({goal}{})", children[0])
            }
            NodeKind::Goal { goal, children } => {
                f.write_str("(")?;
                for (i, c) in children.iter().enumerate() {
                    if i > 0 {
                        write!(f, "{goal}")?;
                    }
                    write!(f, "{c}")?;
                }
                f.write_str(")")
            }
        }
    }
}
