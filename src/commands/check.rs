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
}

pub fn run(a: &CheckArgs) -> Result<ExitCode, String> {
    let tree = super::load_tree(&a.tree)?;
    println!("{tree}");
    if a.draw {
        print!("{}", teamtree_tree::render_ascii(&tree));
    }
    println!("{}", tree.summary());
    Ok(ExitCode::SUCCESS)
}
