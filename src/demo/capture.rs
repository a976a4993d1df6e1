//! Demonstration capture on the twin (seed 6.3.1): for each scripted demonstration the robot
//! asks whether the person is ready (and, before a bad one, whether they will show a bad task),
//! the simulated person moves the objects in the scripted order to their targets, and the robot
//! records the order in which it *saw* objects leave their places. Every demonstration starts
//! from a fresh twin, so the objects are back at their start poses.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use teamtree_hal::Clock;
use teamtree_sim::{Point, Twin};

use super::colors::{blob_spec, paint, palette_names};
use super::error::DemoError;
use super::hand::{Carry, CarryPhase};
use super::script::{is_yes, Kind, Script};
use super::watch::{Eye, MoveLog, Noticed};
use crate::run::{kinematic_twin, Line, Scenario};

/// Which twin the demonstration runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CaptureBackend {
    /// Kinematic twin: the hand carries objects exactly; no camera.
    #[default]
    Kinematic,
    /// MuJoCo physics: objects fall when let go; a rendering camera.
    Mujoco,
}

/// How the robot watches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CaptureCamera {
    /// The twin's true object positions.
    #[default]
    Oracle,
    /// Color blobs in frames the MuJoCo twin renders (teamtree_perception::ColorBlobTracker).
    Render,
}

/// Capture settings; the defaults work on the kinematic twin.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureConfig {
    pub backend: CaptureBackend,
    pub camera: CaptureCamera,
    /// Simulated seconds between two looks of the rendered camera (the oracle looks every
    /// tick of the scenario).
    pub frame_period: f64,
    /// Rendered image size, pixels.
    pub image: (u32, u32),
    /// A blob smaller than this is not the object, pixels.
    pub min_blob_px: f64,
    /// Simulated seconds to wait after the hand is back at rest (objects settle).
    pub settle: f64,
}

impl Default for CaptureConfig {
    fn default() -> Self {
        CaptureConfig {
            backend: CaptureBackend::Kinematic,
            camera: CaptureCamera::Oracle,
            frame_period: 0.1,
            image: (320, 240),
            min_blob_px: 12.0,
            settle: 0.5,
        }
    }
}

/// One demonstration as it went.
#[derive(Debug, Clone, PartialEq)]
pub struct CapturedDemo {
    /// Index in the script's `demos`.
    pub index: usize,
    pub kind: Kind,
    /// What the script had the person do.
    pub scripted: Vec<String>,
    /// The order the robot saw objects move; `None` when the person said "No".
    pub observed: Option<Vec<String>>,
    /// Simulated seconds the demonstration took (0 when skipped).
    pub sim_s: f64,
    /// Wall-clock seconds the capture took (0 when skipped).
    pub wall_s: f64,
    /// Looks the robot took (frames rendered, with the camera).
    pub looks: usize,
}

/// Everything a capture produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    pub demos: Vec<CapturedDemo>,
    pub lines: Vec<Line>,
    /// `oracle` or `camera`.
    pub eye: &'static str,
}

impl Capture {
    /// The observed sequences of one kind, in script order (skipped and empty ones left out).
    pub fn sequences(&self, kind: Kind) -> Vec<Vec<String>> {
        self.demos
            .iter()
            .filter(|d| d.kind == kind)
            .filter_map(|d| d.observed.clone())
            .filter(|o| !o.is_empty())
            .collect()
    }

    /// DEMOS.yaml in the learner's format (`good:` and `bad:` lists of object names); skipped
    /// demonstrations and those where nothing moved are noted in comments.
    pub fn to_yaml(&self, header: &str) -> String {
        let mut s = String::new();
        for l in header.lines() {
            s.push_str(&format!("# {l}\n"));
        }
        for d in &self.demos {
            match &d.observed {
                None => s.push_str(&format!(
                    "# demos[{}] ({}): skipped, the person said no\n",
                    d.index, d.kind
                )),
                Some(o) if o.is_empty() => s.push_str(&format!(
                    "# demos[{}] ({}): the robot saw nothing move; not recorded\n",
                    d.index, d.kind
                )),
                Some(o) if *o != d.scripted => s.push_str(&format!(
                    "# demos[{}] ({}): seen [{}], the script said [{}]\n",
                    d.index,
                    d.kind,
                    o.join(", "),
                    d.scripted.join(", ")
                )),
                Some(_) => {}
            }
        }
        for kind in [Kind::Good, Kind::Bad] {
            let seqs = self.sequences(kind);
            if seqs.is_empty() {
                s.push_str(&format!("{kind}: []\n"));
                continue;
            }
            s.push_str(&format!("{kind}:\n"));
            for q in seqs {
                s.push_str(&format!("  - [{}]\n", q.join(", ")));
            }
        }
        s
    }
}

struct Log<'a> {
    lines: Vec<Line>,
    sink: &'a mut dyn FnMut(&Line),
    /// Simulated seconds of the demonstrations before this one (each starts a fresh twin).
    offset: f64,
}

impl Log<'_> {
    fn say(&mut self, at: f64, agent: &str, text: String) {
        let line = Line {
            at: self.offset + at,
            agent: agent.to_string(),
            text,
        };
        (self.sink)(&line);
        self.lines.push(line);
    }
}

/// The MuJoCo twin of the scenario's table, painted: every object a box of its size in its
/// color, one hand, one Kinect-like camera across the table looking at it.
fn mujoco(s: &Scenario, cfg: &CaptureConfig) -> Result<teamtree_mujoco::MujocoTwin, DemoError> {
    use teamtree_mujoco::{CameraMode, CameraSpec, HandSpec, SceneSpec, Shape, TableSpec};
    let render = cfg.camera == CaptureCamera::Render;
    let objects = s
        .file
        .objects
        .iter()
        .map(|o| {
            teamtree_mujoco::ObjectSpec::new(
                &o.name,
                Shape::Box { size: o.size },
                // Render mode has checked every color is in the palette.
                paint(&o.color).map_or([0.5, 0.5, 0.5, 1.0], |p| p.rgba),
                [o.pose[0], o.pose[1], 0.0],
            )
        })
        .collect();
    let t = s.file.table;
    let scene = SceneSpec {
        table: TableSpec {
            top_center: t,
            ..TableSpec::default()
        },
        objects,
        cameras: vec![CameraSpec {
            position: [t[0] + 0.95, t[1], t[2] + 0.8],
            look_at: t,
            width: cfg.image.0,
            height: cfg.image.1,
            ..CameraSpec::default()
        }],
        hands: HandSpec {
            slots: 1,
            ..HandSpec::default()
        },
        ..SceneSpec::default()
    };
    teamtree_mujoco::MujocoTwin::new(
        scene,
        &teamtree_urdf::baxter(),
        &teamtree_urdf::BAXTER_ARMS,
        if render {
            CameraMode::Rendered
        } else {
            CameraMode::Oracle
        },
    )
    .map_err(|e| DemoError::Mujoco {
        reason: e.to_string(),
    })
}

/// Check what the capture needs from the scenario before anything runs.
fn check(s: &Scenario, cfg: &CaptureConfig) -> Result<(), DemoError> {
    if cfg.camera == CaptureCamera::Render && cfg.backend != CaptureBackend::Mujoco {
        return Err(DemoError::Perception {
            what: "camera render".into(),
            reason: "only the MuJoCo twin renders frames (use --backend mujoco)".into(),
        });
    }
    if !(cfg.frame_period.is_finite() && cfg.frame_period > 0.0) {
        return Err(DemoError::Perception {
            what: "frame period".into(),
            reason: format!("{} must be a positive number of seconds", cfg.frame_period),
        });
    }
    if cfg.camera == CaptureCamera::Render {
        let mut by_color: BTreeMap<&str, &str> = BTreeMap::new();
        for (i, o) in s.file.objects.iter().enumerate() {
            let bad = |reason: String| DemoError::Scenario {
                source_name: s.source.clone(),
                field: format!("objects[{i}].color"),
                reason,
            };
            let p = paint(&o.color).ok_or_else(|| {
                bad(format!(
                    "the camera tracks colors, and '{}' is not one it can tell apart (use one \
                     of {})",
                    o.color,
                    palette_names().join(", ")
                ))
            })?;
            if let Some(other) = by_color.insert(p.name, &o.name) {
                return Err(bad(format!(
                    "'{}' is also the color of '{other}'; the camera tells objects apart by color",
                    o.color
                )));
            }
        }
    }
    Ok(())
}

/// The person's hand moves the objects of one demonstration, the robot watching.
fn demonstrate(
    s: &Scenario,
    script: &Script,
    cfg: &CaptureConfig,
    index: usize,
    log: &mut Log,
) -> Result<CapturedDemo, DemoError> {
    let demo = &script.demos[index];
    let wall = Instant::now();
    let twin: Box<dyn Twin> = match cfg.backend {
        CaptureBackend::Kinematic => Box::new(kinematic_twin(s).map_err(|e| DemoError::Run {
            reason: e.to_string(),
        })?),
        CaptureBackend::Mujoco => Box::new(mujoco(s, cfg)?),
    };
    let twin = twin.as_ref();
    let person = &script.person;
    twin.add_hand(&person.name, person.rest)?;
    let mut eye = match cfg.camera {
        CaptureCamera::Oracle => Eye::oracle(twin),
        CaptureCamera::Render => {
            let specs = s
                .file
                .objects
                .iter()
                .filter_map(|o| {
                    paint(&o.color).and_then(|p| blob_spec(&o.name, p, cfg.min_blob_px))
                })
                .collect();
            Eye::camera(twin, "kinect", specs)?
        }
    };
    let clock = twin.clock();
    let now = || clock.now().as_secs_f64();
    let targets: BTreeMap<&str, Point> = s
        .file
        .objects
        .iter()
        .map(|o| (o.name.as_str(), o.target))
        .collect();
    let mut moves = MoveLog::new();
    let mut looks = 0usize;
    let mut look = |eye: &mut Eye, moves: &mut MoveLog, log: &mut Log| -> Result<(), DemoError> {
        let at = now();
        let seen = eye.look(twin)?;
        looks += 1;
        for n in moves.record(at, &seen) {
            match n {
                Noticed::Moved {
                    object,
                    displacement,
                } => log.say(
                    at,
                    "robot",
                    format!(
                        "sees the {object} move ({}: {:.0} {} from its place)",
                        eye.name(),
                        if displacement < 1.0 {
                            displacement * 100.0
                        } else {
                            displacement
                        },
                        if displacement < 1.0 { "cm" } else { "px" }
                    ),
                ),
                Noticed::Back { object } => {
                    log.say(at, "robot", format!("sees the {object} back in its place"))
                }
            }
        }
        Ok(())
    };
    look(&mut eye, &mut moves, log)?;
    let period = match cfg.camera {
        CaptureCamera::Oracle => s.file.tick,
        CaptureCamera::Render => cfg.frame_period.max(s.file.tick),
    };
    let tick = Duration::from_secs_f64(s.file.tick);
    let limit = s.file.max_time;
    let mut next_look = now() + period;
    let mut queue = demo.order.iter();
    let mut task: Option<Carry> = None;
    // Carry parts clear of the others: the carried part's centre at twice the tallest part's
    // height plus 4 cm above the table.
    let tallest = s
        .file
        .objects
        .iter()
        .map(|o| o.size[2])
        .fold(0.0_f64, f64::max);
    let mut settle_until: Option<f64> = None;
    loop {
        let start_next = match &task {
            None => true,
            Some(t) => t.placed(),
        };
        if start_next && settle_until.is_none() {
            match queue.next() {
                Some(object) => {
                    let target =
                        targets
                            .get(object.as_str())
                            .copied()
                            .ok_or_else(|| DemoError::Script {
                                source_name: script.source.clone(),
                                field: format!("demos[{index}]"),
                                reason: format!("no object '{object}' in the scenario"),
                            })?;
                    task = Some(Carry::start(
                        twin,
                        &person.name,
                        object,
                        target,
                        person.speed,
                        person.rest,
                        2.0 * tallest + 0.04,
                    )?);
                    log.say(now(), &person.name, format!("reaches for the {object}"));
                }
                None => {
                    if task.as_ref().is_none_or(|t| t.phase() == CarryPhase::Done) {
                        settle_until = Some(now() + cfg.settle);
                    }
                }
            }
        }
        if settle_until.is_some_and(|u| now() >= u) {
            look(&mut eye, &mut moves, log)?;
            break;
        }
        if now() > limit {
            return Err(DemoError::Unfinished {
                index,
                kind: demo.kind.to_string(),
                limit_s: limit,
                what: match &task {
                    Some(t) => format!("the {} is {:?}", t.object, t.phase()),
                    None => "nothing started".into(),
                },
            });
        }
        twin.step(tick)?;
        if let Some(t) = task.as_mut() {
            let was = t.placed();
            t.update(twin)?;
            if t.placed() && !was {
                log.say(now(), &person.name, format!("places the {}", t.object));
            }
        }
        if now() + 1e-9 >= next_look {
            look(&mut eye, &mut moves, log)?;
            next_look += period;
        }
    }
    Ok(CapturedDemo {
        index,
        kind: demo.kind,
        scripted: demo.order.clone(),
        observed: Some(moves.sequence()),
        sim_s: now(),
        wall_s: wall.elapsed().as_secs_f64(),
        looks,
    })
}

/// Run every scripted demonstration on a fresh twin and record what the robot saw. `on_line`
/// gets each progress line as it happens.
pub fn capture(
    s: &Scenario,
    script: &Script,
    cfg: &CaptureConfig,
    on_line: &mut dyn FnMut(&Line),
) -> Result<Capture, DemoError> {
    check(s, cfg)?;
    let mut log = Log {
        lines: Vec::new(),
        sink: on_line,
        offset: 0.0,
    };
    let mut demos = Vec::new();
    for (i, d) in script.demos.iter().enumerate() {
        let who = script.person.name.as_str();
        let mut questions = Vec::new();
        if d.kind == Kind::Bad {
            questions.push((script.question(&script.ask_bad), d.willing.as_str()));
        }
        questions.push((script.question(&script.ask_ready), d.ready.as_str()));
        let mut declined = false;
        for (q, a) in questions {
            log.say(0.0, "robot", format!("says \"{q}\""));
            log.say(0.0, who, format!("says \"{a}\""));
            if !is_yes(a) {
                declined = true;
                break;
            }
        }
        if declined {
            log.say(
                0.0,
                "robot",
                format!("skips {} demonstration {i}: the person said no", d.kind),
            );
            demos.push(CapturedDemo {
                index: i,
                kind: d.kind,
                scripted: d.order.clone(),
                observed: None,
                sim_s: 0.0,
                wall_s: 0.0,
                looks: 0,
            });
            continue;
        }
        log.say(
            0.0,
            "robot",
            format!("records {} demonstration {i}", d.kind),
        );
        let c = demonstrate(s, script, cfg, i, &mut log)?;
        let seen = c.observed.clone().unwrap_or_default();
        log.say(
            c.sim_s,
            "robot",
            format!(
                "recorded {} demonstration {i}: [{}]{}",
                d.kind,
                seen.join(", "),
                if seen == d.order {
                    String::new()
                } else {
                    format!(" (the script said [{}])", d.order.join(", "))
                }
            ),
        );
        log.offset += c.sim_s;
        demos.push(c);
    }
    Ok(Capture {
        demos,
        lines: log.lines,
        eye: match cfg.camera {
            CaptureCamera::Oracle => "oracle",
            CaptureCamera::Render => "camera",
        },
    })
}
