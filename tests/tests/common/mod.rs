//! What the end-to-end scenario tests share: loading an example, a silent observer, the
//! transcript for failure messages, and the "placed or left alone" check.

#![allow(dead_code)]

use std::path::PathBuf;

use teamtree::run::{Observer, RunReport, Scenario, PLACED_WITHIN};

/// An observer that keeps nothing.
pub struct Quiet;

impl Observer for Quiet {}

pub fn example_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../examples")
        .join(name)
}

pub fn example(name: &str) -> Scenario {
    Scenario::load(&example_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

pub fn transcript(r: &RunReport) -> String {
    r.lines
        .iter()
        .map(|l| l.to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

/// Done, and every object within 2 cm of its target, except the unchosen alternatives of an
/// OR (and objects whose target is where they start), which stay within `settled_within`
/// metres of where they started (0 on the kinematic twin; physics lets boxes settle).
pub fn assert_placed_or_untouched(r: &RunReport, settled_within: f64) {
    assert!(r.completed, "{}: not done:\n{}", r.name, transcript(r));
    for o in &r.objects {
        if o.error_m <= PLACED_WITHIN {
            continue;
        }
        assert!(
            o.moved_m <= settled_within,
            "{}: the {} is {:.3} m from its target and {:.3} m from its start\n{}",
            r.name,
            o.name,
            o.error_m,
            o.moved_m,
            transcript(r)
        );
    }
}

/// The two collisions of the seed's Fig. 4.5 on the tea table, in order: the person lets the
/// robot finish the cup and keeps the apple.
pub fn assert_fig_4_5_collisions(r: &RunReport) {
    let got: Vec<(&str, &str, &str)> = r
        .collisions
        .iter()
        .map(|c| (c.object.as_str(), c.human.as_str(), c.resolution.as_str()))
        .collect();
    assert_eq!(
        got,
        vec![
            ("cup", "human1", "robot-continues"),
            ("apple", "human1", "human-continues")
        ],
        "{}",
        transcript(r)
    );
}
