//! The task tree: what the team has to do and under which constraints (seed chapters 3–4).
//!
//! - [`Node`]: goal nodes (THEN, AND, OR, WHILE, SKILL) over behavior leaves (`PLACE cup`).
//! - [`parse`] reads the seed's notation, infix `((PLACE cup)THEN(PLACE tea))`, prefix
//!   `(AND(PLACE a)(PLACE b))` or any mix, keywords in any case; [`Node`]'s `Display` prints the
//!   one canonical form, and parsing it gives back the same tree.
//! - [`validate`] enforces the structural rules; errors carry a [`Pos`] (line, column).
//! - [`yaml`] is the file form; [`FlatTree`] is the indexed form the runtime executes.

mod error;
mod flat;
mod model;
mod notation;
mod render;
mod validate;
pub mod yaml;

pub use error::{Pos, TreeError};
pub use flat::{FlatKind, FlatNode, FlatTree, NodeId};
pub use model::{Action, Behavior, Goal, Node, NodeKind};
pub use notation::parse;
pub use render::render_ascii;
pub use validate::validate;

/// Read a tree from text that is either notation or a YAML file body (decided by the first
/// non-blank character: `(` means notation). `source` names the input in errors.
pub fn load(text: &str, source: &str) -> Result<Node, TreeError> {
    let node = if text.trim_start().starts_with('(') {
        parse(text)
    } else {
        yaml::from_yaml(text)
    };
    node.map_err(|e| e.in_source(source))
}
