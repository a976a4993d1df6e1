use std::collections::HashMap;

use crate::model::{Action, Goal, Node, NodeKind};
use crate::{Pos, TreeError};

/// Where each object is used: its position and the SKILL branches (skill id, child) above it.
type Uses<'a> = HashMap<&'a str, Vec<(Pos, Vec<(usize, usize)>)>>;

/// The structural rules every tree obeys, whatever it was read from:
/// - a goal has at least two children (a SKILL at least one);
/// - HOLD appears only as a direct child of WHILE;
/// - an object is used by one behavior only, except in different children of a SKILL, where
///   just one child ever runs.
pub fn validate(root: &Node) -> Result<(), TreeError> {
    let mut seen: Uses = HashMap::new();
    let mut skill_path = Vec::new();
    let mut skill_counter = 0usize;
    walk(root, None, &mut seen, &mut skill_path, &mut skill_counter)
}

fn walk<'a>(
    node: &'a Node,
    parent: Option<Goal>,
    seen: &mut Uses<'a>,
    skill_path: &mut Vec<(usize, usize)>,
    skill_counter: &mut usize,
) -> Result<(), TreeError> {
    match &node.kind {
        NodeKind::Behavior(b) => {
            if b.action == Action::Hold && parent != Some(Goal::While) {
                return Err(TreeError::HoldOutsideWhile {
                    pos: node.pos,
                    object: b.object.clone(),
                });
            }
            let uses = seen.entry(b.object.as_str()).or_default();
            for (first, path) in uses.iter() {
                if !in_different_skills(path, skill_path) {
                    return Err(TreeError::DuplicateObject {
                        pos: node.pos,
                        object: b.object.clone(),
                        first: *first,
                    });
                }
            }
            uses.push((node.pos, skill_path.clone()));
            Ok(())
        }
        NodeKind::Goal { goal, children } => {
            if children.len() < goal.min_children() {
                return Err(TreeError::TooFewChildren {
                    pos: node.pos,
                    kind: goal.to_string(),
                    min: goal.min_children(),
                    got: children.len(),
                });
            }
            let skill_id = *skill_counter;
            if *goal == Goal::Skill {
                *skill_counter += 1;
            }
            for (i, c) in children.iter().enumerate() {
                if *goal == Goal::Skill {
                    skill_path.push((skill_id, i));
                }
                walk(c, Some(*goal), seen, skill_path, skill_counter)?;
                if *goal == Goal::Skill {
                    skill_path.pop();
                }
            }
            Ok(())
        }
    }
}

/// True when the two places sit under different children of one SKILL node.
fn in_different_skills(a: &[(usize, usize)], b: &[(usize, usize)]) -> bool {
    a.iter()
        .any(|(sa, ca)| b.iter().any(|(sb, cb)| sa == sb && ca != cb))
}
