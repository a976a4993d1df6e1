//! `teamtree run` scenarios end to end on the MuJoCo twin: the same agents, plans and
//! dialogues as on the kinematic twin, but the arms are position servos in physics, grasps
//! are finger contacts (a weld engages only when both pads touch the object) and placed
//! objects fall and rest on what is under them.

mod common;
use common::{transcript, Quiet};

use teamtree::run::{run_scenario, Backend, RunReport, Scenario, PLACED_WITHIN};

/// How far (m) an object nobody moved may settle from where it started (boxes sink a
/// fraction of a millimetre into the table as the contacts take their weight).
const SETTLED_WITHIN: f64 = 0.002;

fn example(name: &str) -> Scenario {
    on_mujoco(common::example(name))
}

fn on_mujoco(mut s: Scenario) -> Scenario {
    s.file.backend = Backend::Mujoco;
    s
}

fn run(s: &Scenario, seed: Option<u64>) -> RunReport {
    run_scenario(s, seed, &mut Quiet).unwrap_or_else(|e| panic!("{e}"))
}

fn assert_placed_or_untouched(r: &RunReport) {
    common::assert_placed_or_untouched(r, SETTLED_WITHIN);
}

#[test]
fn tea_table_on_physics_completes_with_both_collisions_of_fig_4_5() {
    let s = example("tea_table.scenario.yaml");
    let r = run(&s, None);
    assert_placed_or_untouched(&r);
    common::assert_fig_4_5_collisions(&r);
    // Who did what: the robot finished the cup it was let go on with, the person the apple.
    let done = |agent: &str| -> Vec<String> {
        r.agents
            .iter()
            .find(|a| a.name == agent)
            .map(|a| a.done.clone())
            .unwrap_or_default()
    };
    assert!(done("left").contains(&"cup".to_string()), "{:?}", r.agents);
    assert_eq!(done("human1"), vec!["apple".to_string()], "{:?}", r.agents);
    assert!(r.faults.is_empty(), "{:?}\n{}", r.faults, transcript(&r));
}

/// Keeps every camera picture a live view would get.
#[derive(Default)]
struct Pictures {
    got: Vec<(f64, String, Vec<u8>)>,
}

impl teamtree::run::Observer for Pictures {
    fn wants_pictures(&self) -> bool {
        true
    }
    fn picture(&mut self, at: teamtree_hal::Time, camera: &str, png: &[u8]) {
        self.got
            .push((at.as_secs_f64(), camera.to_string(), png.to_vec()));
    }
}

/// The pictures come at most every `PICTURE_EVERY` of run time, from the one camera, as PNGs
/// of the rendered frame; on those where the detector found the hand its box is drawn in
/// `HAND_BOX` and its centre in `HAND_CENTRE`.
fn check_pictures(got: &[(f64, String, Vec<u8>)]) {
    let every = teamtree::run::PICTURE_EVERY.as_secs_f64();
    // The camera looks only while the intent system follows the hand (the person's reaches).
    assert!(got.len() >= 3, "{} pictures", got.len());
    for w in got.windows(2) {
        assert!(
            w[1].0 - w[0].0 >= every - 1e-9,
            "pictures at {} and {}",
            w[0].0,
            w[1].0
        );
    }
    let cameras: std::collections::BTreeSet<&str> = got.iter().map(|g| g.1.as_str()).collect();
    assert_eq!(cameras.len(), 1, "{cameras:?}");
    let near = |px: &[u8], rgb: [u8; 3]| {
        // BGR
        (0..3).all(|i| (px[2 - i] as i32 - rgb[i] as i32).abs() <= 40)
    };
    let mut boxed = 0;
    for (at, _, png) in got {
        let img = teamtree_perception::overlay::decode_png(png)
            .unwrap_or_else(|e| panic!("the picture at {at} s: {e}"));
        assert!(
            img.width >= 640 && img.height > 0,
            "{}x{}",
            img.width,
            img.height
        );
        let px = img.data.chunks_exact(3);
        let edge = px
            .clone()
            .filter(|p| near(p, teamtree_perception::overlay::HAND_BOX))
            .count();
        let centre = px
            .filter(|p| near(p, teamtree_perception::overlay::HAND_CENTRE))
            .count();
        if edge > 20 && centre > 0 {
            if boxed == 0 {
                // For a person to look at.
                let path =
                    std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("camera_hand.png");
                std::fs::write(&path, png).expect("picture written");
                println!("picture: {}", path.display());
            }
            boxed += 1;
        }
    }
    assert!(
        boxed * 2 >= got.len(),
        "the hand's box is drawn on {boxed} of {} pictures",
        got.len()
    );
}

/// `camera: { mode: render }`: the intent system gets the person's hand from the OpenCV hand
/// detector on the twin's rendered colour + depth frames, never from the twin's truth, and
/// still finds both collisions of Fig. 4.5 with the same resolutions as with true positions.
#[test]
fn tea_table_seen_through_the_rendered_camera_has_both_collisions() {
    let mut s = example("tea_table.scenario.yaml");
    s.file.camera.mode = teamtree::run::CameraMode::Render;
    let mut pictures = Pictures::default();
    let r = run_scenario(&s, None, &mut pictures).unwrap_or_else(|e| panic!("{e}"));
    assert_placed_or_untouched(&r);
    common::assert_fig_4_5_collisions(&r);
    check_pictures(&pictures.got);
    // The camera looked while the person reached and found the hand in most frames.
    assert_eq!(r.sightings.len(), 1, "{:?}", r.sightings);
    let sight = &r.sightings[0];
    assert_eq!(sight.person, "human1");
    assert!(
        sight.frames > 20 && sight.found * 10 >= sight.frames * 8,
        "{sight:?}"
    );
    // Two people cannot be told apart by one hand detector: refused, naming the field.
    let mut two = example("tea_table.scenario.yaml");
    two.file.camera.mode = teamtree::run::CameraMode::Render;
    let mut second = two.file.agents.humans[0].clone();
    second.name = "human2".into();
    two.file.agents.humans.push(second);
    let e = run_scenario(&two, None, &mut Quiet).expect_err("two people in render mode");
    assert!(e.to_string().contains("camera.mode"), "{e}");
}

#[test]
fn the_other_examples_complete_on_physics_with_their_objects_placed() {
    for name in [
        "tea_making.scenario.yaml",
        "sandwich.scenario.yaml",
        "thirsty.scenario.yaml",
        "tea_pour.scenario.yaml",
    ] {
        let s = example(name);
        let r = run(&s, None);
        assert_placed_or_untouched(&r);
    }
}

#[test]
fn a_stacked_tabletop_is_built_on_physics() {
    // examples/tabletop.scenario.yaml: two legs, a bar on each, a top across both bars; the
    // dropped-object fault is kept.
    let s = example("tabletop.scenario.yaml");
    let r = run(&s, None);
    assert_placed_or_untouched(&r);
    // Exactly one top is on the bars (the OR), resting on them, not floating: its point is
    // where the scenario says, 2 cm of bar above 4 cm of leg.
    let on_top: Vec<&str> = r
        .objects
        .iter()
        .filter(|o| o.name.ends_with("_top") && o.error_m <= PLACED_WITHIN)
        .map(|o| o.name.as_str())
        .collect();
    assert_eq!(on_top.len(), 1, "{on_top:?}\n{}", transcript(&r));
}

#[test]
fn the_same_seed_gives_the_same_physics_run() {
    let s = example("tea_table.scenario.yaml");
    let a = run(&s, Some(5));
    let b = run(&s, Some(5));
    assert_eq!(a.lines, b.lines);
    assert_eq!(a.executions, b.executions);
    assert_eq!(a.collisions, b.collisions);
    assert_eq!(a.objects, b.objects);
    assert_eq!(a.time_s, b.time_s);
}

#[test]
fn an_unknown_colour_is_refused_naming_the_object() {
    let text = r#"
tree: "(PLACE cup)"
objects:
  - { name: cup, color: skin-ish, pose: [0.0, 0.30, 0.04], target: [-0.10, 0.15, 0.04] }
"#;
    let s = on_mujoco(Scenario::parse(text, "inline").unwrap_or_else(|e| panic!("{e}")));
    let e = run_scenario(&s, None, &mut Quiet).expect_err("an unknown colour runs");
    let msg = e.to_string();
    assert!(msg.contains("objects[0].color"), "{msg}");
    assert!(msg.contains("skin-ish"), "{msg}");
}
