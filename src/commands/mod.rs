//! One file per subcommand. Each `run` returns the exit code, or an error message (exit 2).

pub mod agent;
pub mod ask;
pub mod bag;
pub mod baxter;
pub mod bench;
pub mod bench_peer;
pub mod bench_render;
pub mod bench_scenarios;
pub mod bench_view;
pub mod calibrate;
pub mod check;
pub mod demo;
pub mod kinematics;
pub mod lab;
pub mod learn;
pub mod perceive;
pub mod run;
pub mod simulate;
pub mod twin;
pub mod view;

/// Read a tree given as notation on the command line or as a file (notation or YAML).
pub fn load_tree(arg: &str) -> Result<teamtree_tree::Node, String> {
    let path = std::path::Path::new(arg);
    if !arg.trim_start().starts_with('(') && path.exists() {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {arg}: {e}"))?;
        teamtree_tree::load(&text, arg).map_err(|e| e.to_string())
    } else if arg.trim_start().starts_with('(') {
        teamtree_tree::load(arg, "<argument>").map_err(|e| e.to_string())
    } else {
        Err(format!(
            "'{arg}' is neither a file nor a tree in notation (a tree starts with '(')"
        ))
    }
}
