use crate::model::{Node, NodeKind};

/// The tree drawn with box characters, one node a line:
/// ```text
/// THEN
/// ├── PLACE cup
/// └── AND
///     ├── PLACE tea
///     └── PLACE sugar
/// ```
pub fn render_ascii(root: &Node) -> String {
    let mut out = String::new();
    line(root, "", true, true, &mut out);
    out
}

fn line(node: &Node, prefix: &str, last: bool, root: bool, out: &mut String) {
    let label = match &node.kind {
        NodeKind::Behavior(b) => b.to_string(),
        NodeKind::Goal { goal, .. } => goal.to_string(),
    };
    if root {
        out.push_str(&label);
    } else {
        out.push_str(prefix);
        out.push_str(if last { "└── " } else { "├── " });
        out.push_str(&label);
    }
    out.push('\n');
    let child_prefix = if root {
        String::new()
    } else {
        format!("{prefix}{}", if last { "    " } else { "│   " })
    };
    let n = node.children().len();
    for (i, c) in node.children().iter().enumerate() {
        line(c, &child_prefix, i + 1 == n, false, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_the_tea_tree() {
        let t = crate::parse("((Place Cup)THEN((Place Tea)AND(Place Sugar)))").expect("valid");
        assert_eq!(
            render_ascii(&t),
            "THEN\n├── PLACE cup\n└── AND\n    ├── PLACE tea\n    └── PLACE sugar\n"
        );
    }
}
