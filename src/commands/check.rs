use super::CliError;
use std::process::ExitCode;

/// Print the canonical form and a one-line summary; exit 2 with the error on bad input.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  teamtree check '((Place Cup)THEN((Place Tea)AND(Place Sugar)))'\n  teamtree check examples/tea_table.tree --draw"
)]
pub struct CheckArgs {
    /// A tree in notation (infix `((A)THEN(B))`, prefix `(THEN(A)(B))`, or mixed), or a file
    /// holding one (notation or YAML).
    pub tree: String,
    /// Also draw the tree.
    #[arg(long)]
    pub draw: bool,
    /// One JSON document on standard output: canonical, hash (hex, what peers compare),
    /// behaviors (in order), goals (count per kind), depth, and with --draw the drawing.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &CheckArgs) -> Result<ExitCode, CliError> {
    let tree = super::load_tree(&a.tree)?;
    if a.json {
        let flat = teamtree_tree::FlatTree::new(&tree);
        let mut goals = std::collections::BTreeMap::new();
        for n in &flat.nodes {
            if let teamtree_tree::FlatKind::Goal(g) = &n.kind {
                *goals.entry(g.to_string()).or_insert(0usize) += 1;
            }
        }
        let v = serde_json::json!({
            "canonical": flat.canonical,
            "hash": format!("{:016x}", flat.hash),
            "behaviors": flat.behaviors.iter().map(|b| flat.label(*b)).collect::<Vec<_>>(),
            "goals": goals,
            "depth": flat.nodes.iter().map(|n| n.depth + 1).max().unwrap_or(0),
            "drawing": a.draw.then(|| teamtree_tree::render_ascii(&tree)),
        });
        println!("{v}");
        return Ok(ExitCode::SUCCESS);
    }
    println!("{tree}");
    if a.draw {
        print!("{}", teamtree_tree::render_ascii(&tree));
    }
    println!("{}", tree.summary());
    Ok(ExitCode::SUCCESS)
}
