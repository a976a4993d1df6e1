//! print -> parse is the identity on random valid trees, in notation and in YAML.

use proptest::prelude::*;
use teamtree_tree::{parse, yaml, Action, Goal, Node};

fn arb_tree() -> impl Strategy<Value = Node> {
    let leaf = prop_oneof![
        Just(Action::Place),
        Just(Action::Pick),
        Just(Action::PickAndPlace),
        Just(Action::Pour)
    ]
    .prop_map(|a| Node::behavior(a, "x"));
    leaf.prop_recursive(4, 40, 5, |inner| {
        (
            prop_oneof![
                Just(Goal::Then),
                Just(Goal::And),
                Just(Goal::Or),
                Just(Goal::While)
            ],
            prop::collection::vec(inner, 2..5),
        )
            .prop_map(|(g, c)| Node::goal(g, c))
    })
    .prop_map(number_objects)
}

/// Give every behavior its own object so the tree is valid.
fn number_objects(mut n: Node) -> Node {
    fn go(n: &mut Node, k: &mut usize) {
        match &mut n.kind {
            teamtree_tree::NodeKind::Behavior(b) => {
                b.object = format!("obj{k}");
                *k += 1;
            }
            teamtree_tree::NodeKind::Goal { children, .. } => {
                children.iter_mut().for_each(|c| go(c, k))
            }
        }
    }
    go(&mut n, &mut 0);
    n
}

proptest! {
    #[test]
    fn canonical_print_parses_back(t in arb_tree()) {
        let text = t.to_string();
        let back = parse(&text).map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?;
        prop_assert_eq!(&back, &t);
        prop_assert_eq!(back.to_string(), text);
    }

    #[test]
    fn yaml_form_parses_back(t in arb_tree()) {
        let y = yaml::to_yaml(&t);
        let back = yaml::from_yaml(&y).map_err(|e| TestCaseError::fail(format!("{y}: {e}")))?;
        prop_assert_eq!(back, t);
    }
}
