//! The scenario file: what `teamtree run` executes. Every option but the tree and the objects has
//! a default that works on the kinematic twin; unknown fields are refused by name.

use std::collections::{BTreeMap, BTreeSet};

use serde::Deserialize;
use teamtree_sim::{Point, Side};
use teamtree_tree::{yaml::YamlNode, FlatTree};

use super::error::{RequestError, RunError};

/// A scenario as the YAML file holds it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// A title for the summary.
    #[serde(default)]
    pub name: Option<String>,
    /// The task tree: notation or a YAML node. Leave it out when a `request` chooses the skill.
    #[serde(default)]
    pub tree: Option<YamlNode>,
    /// A spoken request ("I am thirsty") that chooses and refines a skill (seed chapter 7)
    /// instead of a fixed tree.
    #[serde(default)]
    pub request: Option<RequestFile>,
    #[serde(default)]
    pub agents: AgentsFile,
    pub objects: Vec<ObjectFile>,
    /// Who answers the robot's question in a collision.
    #[serde(default)]
    pub dialogue: DialogueMode,
    #[serde(default)]
    pub backend: Backend,
    #[serde(default)]
    pub camera: CameraFile,
    #[serde(default)]
    pub faults: Vec<FaultFile>,
    /// How the robot talks to people: `text` (default), or `{ audio: { dir: DIR } }`:
    /// espeak-ng speaks every line into a WAV under DIR and pocketsphinx hears the answers.
    #[serde(default)]
    pub speech: SpeechFile,
    /// How robots choose what to claim: `time` (default: by expected finish times, leaving a
    /// step to a faster free person; see teamtree-runtime's allocation) or `seed` (the seed's
    /// rule: the highest activation potential, at once).
    #[serde(default)]
    pub allocation: AllocationMode,
    /// Seed of the network delays and the people's reaction times (`--seed` overrides it).
    #[serde(default = "one")]
    pub seed: u64,
    /// Update period of every agent and of the twin, seconds.
    #[serde(default = "default_tick")]
    pub tick: f64,
    /// Give up after this many simulated seconds.
    #[serde(default = "default_max_time")]
    pub max_time: f64,
    /// The table frame's origin in Baxter's base frame, metres.
    #[serde(default = "default_table")]
    pub table: Point,
}

/// What a person asks for, and how they answer the robot's follow-up questions.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RequestFile {
    /// Who speaks.
    #[serde(default = "default_requester")]
    pub by: String,
    /// The utterance, e.g. "I am thirsty".
    pub utterance: String,
    /// The skills file (see examples/skills.yaml), relative to this scenario file.
    pub skills: String,
    /// Answers to the robot's questions, in order ("yes", "no", ...); when they run out the
    /// robot takes its default.
    #[serde(default)]
    pub answers: Vec<String>,
    /// How the skill is chosen: `seed` (default; WordNet and commonsense atoms), `embedding`
    /// or `fused` (with the sentence-embedding model, see docs/skills.md).
    #[serde(default)]
    pub method: RequestMethod,
}

/// [`RequestFile::method`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RequestMethod {
    #[default]
    Seed,
    Embedding,
    Fused,
}

fn default_requester() -> String {
    "human1".to_string()
}

fn one() -> u64 {
    1
}
fn default_tick() -> f64 {
    0.02
}
fn default_max_time() -> f64 {
    300.0
}
fn default_table() -> Point {
    [0.65, 0.0, -0.20]
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentsFile {
    #[serde(default = "default_robots")]
    pub robots: Vec<RobotFile>,
    #[serde(default)]
    pub humans: Vec<HumanFile>,
}

impl AgentsFile {
    /// The robots' names, in file order.
    pub fn robot_names(&self) -> Vec<String> {
        self.robots.iter().map(|r| r.name.clone()).collect()
    }

    /// The people's names, in file order.
    pub fn human_names(&self) -> Vec<String> {
        self.humans.iter().map(|h| h.name.clone()).collect()
    }
}

impl Default for AgentsFile {
    fn default() -> Self {
        AgentsFile {
            robots: default_robots(),
            humans: Vec::new(),
        }
    }
}

fn default_robots() -> Vec<RobotFile> {
    ["left", "right"]
        .iter()
        .map(|s| RobotFile {
            name: s.to_string(),
            arm: s.to_string(),
        })
        .collect()
}

/// One Baxter arm as a teammate.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub name: String,
    /// `left` or `right`.
    pub arm: String,
}

/// How a simulated person picks what to do and answers the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// The nearest behavior the constraints allow and nobody is on; answers "Yes".
    Greedy,
    /// The objects of `script` in order, whoever is on them (to force collisions); greedy while
    /// the next one is not allowed yet, and after the script.
    FollowScript,
    /// Greedy at half speed with twice the pauses.
    Slow,
    /// Greedy, and never yields in a dialogue ("No").
    Stubborn,
}

/// How robots choose what to claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum AllocationMode {
    #[default]
    Time,
    Seed,
}

/// A person's answer to "Should I grab the X?".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Answer {
    /// The robot goes on; the person moves on.
    Yes,
    /// The person keeps it; the robot yields.
    No,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanFile {
    pub name: String,
    #[serde(default = "default_policy")]
    pub policy: Policy,
    /// Hand speed, m/s.
    #[serde(default = "default_speed")]
    pub speed: f64,
    /// Objects in order (follow-script).
    #[serde(default)]
    pub script: Vec<String>,
    /// Answers by object; the policy's answer for the others.
    #[serde(default)]
    pub answers: BTreeMap<String, Answer>,
    /// Answers to the robot's fault dialogues (seed 3.3), in order, by object: e.g.
    /// `cup: [yes]` ("Can we try again?" yes: put it back, the robot retries) or
    /// `cup: [no, yes]` (no, but "Will you place it?" yes: the person does it). Unlisted:
    /// `[yes]`, or `[no, yes]` for a stubborn person.
    #[serde(default)]
    pub fault_answers: BTreeMap<String, Vec<Answer>>,
    /// Seconds before the person first reaches for anything.
    #[serde(default)]
    pub start_after: f64,
    /// Seconds the person pauses before choosing the next object.
    #[serde(default = "default_think")]
    pub think: f64,
    /// Where the hand rests, in the table frame.
    #[serde(default = "default_rest")]
    pub rest: Point,
}

fn default_policy() -> Policy {
    Policy::Greedy
}
fn default_speed() -> f64 {
    0.4
}
fn default_think() -> f64 {
    0.5
}
fn default_rest() -> Point {
    [0.45, 0.0, 0.10]
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectFile {
    pub name: String,
    /// Bounding box, metres.
    #[serde(default = "default_size")]
    pub size: [f64; 3],
    /// For a rendering twin (MuJoCo) and camera perception; the kinematic twin ignores it.
    #[serde(default = "default_color")]
    #[allow(dead_code)]
    pub color: String,
    /// Where it starts, table frame.
    pub pose: Point,
    /// Where it must end, table frame.
    pub target: Point,
    /// POUR: the object it pours into (the robot tilts it over that object on the way to its
    /// target).
    #[serde(default)]
    pub pour_into: Option<String>,
}

fn default_size() -> [f64; 3] {
    [0.06, 0.06, 0.08]
}
fn default_color() -> String {
    "grey".into()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DialogueMode {
    /// Each person's policy (and `answers`) decides.
    #[default]
    Human,
    /// Every person says "Yes".
    LetRobot,
    /// Every person says "No".
    KeepIt,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Kinematic arms and grippers, no physics (fast; objects follow the gripper exactly).
    Kinematic,
    /// MuJoCo physics (crate teamtree-mujoco): the embedded default.
    #[default]
    Mujoco,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CameraMode {
    /// The seed's intent system (teamtree-intent) fed with the true hand and object positions
    /// from the twin.
    #[default]
    Oracle,
    /// No intent inference: the robots are told the hand's true target `notice` seconds after
    /// the person starts reaching.
    Target,
    /// The seed's intent system fed with the hand the OpenCV hand detector finds on the MuJoCo
    /// twin's rendered colour + depth frames (one person, MuJoCo backend); objects as in
    /// `oracle`.
    Render,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    #[serde(default)]
    pub mode: CameraMode,
    /// `target` mode: seconds from a person starting to reach until the robots are told.
    #[serde(default = "default_notice")]
    pub notice: f64,
}

impl Default for CameraFile {
    fn default() -> Self {
        CameraFile {
            mode: CameraMode::Oracle,
            notice: default_notice(),
        }
    }
}

fn default_notice() -> f64 {
    0.3
}

/// The twin's speech (see `teamtree_sim::SpeechMode`).
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SpeechFile {
    #[default]
    Text,
    Audio {
        dir: std::path::PathBuf,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultKind {
    /// The robot's process dies: its arm stops and it goes silent; the others take over.
    Kill,
    /// The robot's gripper lets go of whatever it holds (at `at`, or the first moment after
    /// it that it holds something).
    Drop,
    /// The robot's next grasp misses: its view of the object is off by `offset` (a perception
    /// error), so the fingers close on nothing and the gripper reports it.
    Miss,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultFile {
    /// Simulated seconds.
    pub at: f64,
    /// A robot's name.
    pub agent: String,
    pub kind: FaultKind,
    /// `miss`: how far off the robot's view of the object is, metres (table frame).
    #[serde(default = "default_miss_offset")]
    pub offset: Point,
}

fn default_miss_offset() -> Point {
    [0.0, 0.08, 0.0]
}

/// A checked scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub file: ScenarioFile,
    pub tree: FlatTree,
    /// Robot name -> arm side.
    pub sides: Vec<(String, Side)>,
    /// Where the scenario came from, for errors.
    pub source: String,
    /// The request dialogue that chose the tree, if any: (speaker, text).
    pub conversation: Vec<(String, String)>,
}

impl Scenario {
    /// Where each object goes (table frame), by name.
    pub fn targets(&self) -> BTreeMap<String, Point> {
        self.file
            .objects
            .iter()
            .map(|o| (o.name.clone(), o.target))
            .collect()
    }

    /// What each poured object pours into (POUR).
    pub fn pours(&self) -> BTreeMap<String, String> {
        self.file
            .objects
            .iter()
            .filter_map(|o| Some((o.name.clone(), o.pour_into.clone()?)))
            .collect()
    }

    /// Parse and check a scenario; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Scenario, RunError> {
        let file: ScenarioFile = serde_saphyr::from_str(text).map_err(|e| RunError::Scenario {
            source_name: source.to_string(),
            field: String::new(),
            reason: e.to_string(),
        })?;
        Scenario::check(file, source)
    }

    pub fn load(path: &std::path::Path) -> Result<Scenario, RunError> {
        let text = std::fs::read_to_string(path).map_err(|source| RunError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Scenario::parse(&text, &path.display().to_string())
    }

    /// [`Scenario::load`], with a request's refinement questions put to `answer` (given the
    /// chosen skill's tree, the requester and the question; it returns the answer) instead of
    /// taking the file's `answers` (`teamtree run --serve --answers page`).
    pub fn load_answering(
        path: &std::path::Path,
        answer: &mut Answerer<'_>,
    ) -> Result<Scenario, RunError> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| RunError::Io {
            path: source.clone(),
            source: e,
        })?;
        let file: ScenarioFile = serde_saphyr::from_str(&text).map_err(|e| RunError::Scenario {
            source_name: source.clone(),
            field: String::new(),
            reason: e.to_string(),
        })?;
        Scenario::check_with(file, &source, Some(answer))
    }

    fn check(file: ScenarioFile, source: &str) -> Result<Scenario, RunError> {
        Scenario::check_with(file, source, None)
    }

    fn check_with(
        file: ScenarioFile,
        source: &str,
        answer: Option<&mut Answerer<'_>>,
    ) -> Result<Scenario, RunError> {
        let bad = |field: String, reason: String| RunError::Scenario {
            source_name: source.to_string(),
            field,
            reason,
        };
        let mut conversation = Vec::new();
        let root = match (&file.tree, &file.request) {
            (Some(t), None) => teamtree_tree::yaml::to_node(t, "tree")
                .and_then(|n| teamtree_tree::validate(&n).map(|()| n))
                .map_err(|e| bad("tree".into(), e.to_string()))?,
            (None, Some(r)) => {
                let objects: Vec<String> = file.objects.iter().map(|o| o.name.clone()).collect();
                choose_from_request(r, &objects, source, &mut conversation, answer).map_err(
                    |e| RunError::Request {
                        source_name: source.to_string(),
                        source: Box::new(e),
                    },
                )?
            }
            (Some(_), Some(_)) => {
                return Err(bad(
                    "request".into(),
                    "give either a tree or a request, not both".into(),
                ))
            }
            (None, None) => {
                return Err(bad(
                    "tree".into(),
                    "a scenario needs a tree or a request".into(),
                ))
            }
        };
        let tree = FlatTree::new(&root);
        let positive = |field: &str, v: f64| -> Result<(), RunError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(field.into(), format!("{v} must be a positive number")))
            }
        };
        positive("tick", file.tick)?;
        positive("max_time", file.max_time)?;
        if file.tick > 1.0 {
            return Err(bad(
                "tick".into(),
                format!("{} s is too coarse (at most 1 s)", file.tick),
            ));
        }
        if !(file.camera.notice.is_finite() && file.camera.notice >= 0.0) {
            return Err(bad(
                "camera.notice".into(),
                format!("{} must be 0 or more seconds", file.camera.notice),
            ));
        }
        let finite = |field: String, p: &[f64]| -> Result<(), RunError> {
            if p.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(bad(field, format!("{p:?} holds a non-finite value")))
            }
        };
        finite("table".into(), &file.table)?;
        let mut names = BTreeSet::new();
        for (i, o) in file.objects.iter().enumerate() {
            let f = format!("objects[{i}]");
            if !names.insert(o.name.clone()) {
                return Err(bad(
                    format!("{f}.name"),
                    format!("'{}' appears twice", o.name),
                ));
            }
            finite(format!("{f}.pose"), &o.pose)?;
            finite(format!("{f}.target"), &o.target)?;
            if !o.size.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(bad(
                    format!("{f}.size"),
                    format!("{:?} must be positive", o.size),
                ));
            }
        }
        for (i, o) in file.objects.iter().enumerate() {
            match &o.pour_into {
                Some(into) if *into == o.name || !names.contains(into) => {
                    return Err(bad(
                        format!("objects[{i}].pour_into"),
                        format!("'{into}' is not another object of the scenario"),
                    ));
                }
                _ => {}
            }
        }
        for b in &tree.behaviors {
            if let Some(beh) = tree.node(*b).behavior() {
                let pours = file
                    .objects
                    .iter()
                    .any(|o| o.name == beh.object && o.pour_into.is_some());
                if beh.action == teamtree_tree::Action::Pour && !pours {
                    return Err(bad(
                        "objects".into(),
                        format!(
                            "'{}': the object '{}' needs `pour_into` (what it pours into)",
                            tree.label(*b),
                            beh.object
                        ),
                    ));
                }
                if !names.contains(&beh.object) {
                    return Err(bad(
                        "objects".into(),
                        format!(
                            "the tree's '{}' has no object '{}'",
                            tree.label(*b),
                            beh.object
                        ),
                    ));
                }
                if !matches!(
                    beh.action,
                    teamtree_tree::Action::Place | teamtree_tree::Action::Pour
                ) {
                    return Err(bad(
                        "tree".into(),
                        format!(
                            "'{}': `teamtree run` executes PLACE and POUR behaviors only",
                            tree.label(*b)
                        ),
                    ));
                }
            }
        }
        let mut agents = BTreeSet::new();
        let mut sides = Vec::new();
        if file.agents.robots.is_empty() && file.agents.humans.is_empty() {
            return Err(bad("agents".into(), "no robots and no humans".into()));
        }
        for (i, r) in file.agents.robots.iter().enumerate() {
            let f = format!("agents.robots[{i}]");
            if !agents.insert(r.name.clone()) || r.name.is_empty() {
                return Err(bad(
                    format!("{f}.name"),
                    format!("'{}' is empty or taken", r.name),
                ));
            }
            let side: Side = r
                .arm
                .parse()
                .map_err(|e: teamtree_hal::HalError| bad(format!("{f}.arm"), e.to_string()))?;
            if sides.iter().any(|(_, s)| *s == side) {
                return Err(bad(
                    format!("{f}.arm"),
                    format!("the {side} arm is used twice"),
                ));
            }
            sides.push((r.name.clone(), side));
        }
        for (i, h) in file.agents.humans.iter().enumerate() {
            let f = format!("agents.humans[{i}]");
            if !agents.insert(h.name.clone()) || h.name.is_empty() {
                return Err(bad(
                    format!("{f}.name"),
                    format!("'{}' is empty or taken", h.name),
                ));
            }
            positive(&format!("{f}.speed"), h.speed)?;
            if !(h.start_after.is_finite() && h.start_after >= 0.0) {
                return Err(bad(
                    format!("{f}.start_after"),
                    format!("{} must be 0 or more", h.start_after),
                ));
            }
            if !(h.think.is_finite() && h.think >= 0.0) {
                return Err(bad(
                    format!("{f}.think"),
                    format!("{} must be 0 or more", h.think),
                ));
            }
            finite(format!("{f}.rest"), &h.rest)?;
            if h.policy == Policy::FollowScript && h.script.is_empty() {
                return Err(bad(
                    format!("{f}.script"),
                    "follow-script needs a script".into(),
                ));
            }
            for (j, o) in h.script.iter().enumerate() {
                if !names.contains(o) {
                    return Err(bad(format!("{f}.script[{j}]"), format!("no object '{o}'")));
                }
            }
            for o in h.answers.keys() {
                if !names.contains(o) {
                    return Err(bad(format!("{f}.answers.{o}"), format!("no object '{o}'")));
                }
            }
            for (o, a) in &h.fault_answers {
                let field = format!("{f}.fault_answers.{o}");
                if !names.contains(o) {
                    return Err(bad(field, format!("no object '{o}'")));
                }
                if a.is_empty() || a.len() > 3 {
                    return Err(bad(
                        field,
                        format!("{} answers: give 1 to 3 (yes/no)", a.len()),
                    ));
                }
            }
        }
        for (i, flt) in file.faults.iter().enumerate() {
            let f = format!("faults[{i}]");
            if !(flt.at.is_finite() && flt.at >= 0.0) {
                return Err(bad(
                    format!("{f}.at"),
                    format!("{} must be 0 or more seconds", flt.at),
                ));
            }
            if !sides.iter().any(|(n, _)| *n == flt.agent) {
                return Err(bad(
                    format!("{f}.agent"),
                    format!("no robot '{}'", flt.agent),
                ));
            }
            finite(format!("{f}.offset"), &flt.offset)?;
        }
        Ok(Scenario {
            file,
            tree,
            sides,
            source: source.to_string(),
            conversation,
        })
    }

    /// The same scenario with only the named agents (for "alone" comparisons).
    pub fn with_only(&self, keep: &[String]) -> Result<Scenario, RunError> {
        for k in keep {
            let known = self.file.agents.robots.iter().any(|r| r.name == *k)
                || self.file.agents.humans.iter().any(|h| h.name == *k);
            if !known {
                return Err(RunError::Scenario {
                    source_name: self.source.clone(),
                    field: "agents".into(),
                    reason: format!("no agent '{k}' to keep"),
                });
            }
        }
        let mut file = self.file.clone();
        file.agents.robots.retain(|r| keep.contains(&r.name));
        file.agents.humans.retain(|h| keep.contains(&h.name));
        file.faults.retain(|f| keep.contains(&f.agent));
        Scenario::check(file, &self.source)
    }
}

/// Who answers a request's refinement questions: given the chosen skill's tree, who made the
/// request and the question, their answer (an error ends the request, e.g. a stop from the
/// page).
pub type Answerer<'a> =
    dyn FnMut(&teamtree_tree::Node, &str, &str) -> Result<String, AnswerFailure> + 'a;

/// Why no answer came (the page stopped the run, the live view would not start).
pub type AnswerFailure = Box<dyn std::error::Error + Send + Sync>;

/// Choose a skill for the request with the semantic memory, then refine it with the person's
/// answers (seed chapter 7 and its future work): the tree that comes out is what runs. The
/// answers are the file's, in order, unless `answer` is given.
fn choose_from_request(
    r: &RequestFile,
    objects: &[String],
    source: &str,
    conversation: &mut Vec<(String, String)>,
    mut answer: Option<&mut Answerer<'_>>,
) -> Result<teamtree_tree::Node, RequestError> {
    use teamtree_semantic::{
        choose, Aggregation, DialogueOutcome, MemoryConfig, Method, RefineDialogue, Selection,
        SemanticMemory, SkillSet, Turn,
    };
    let base = std::path::Path::new(source)
        .parent()
        .unwrap_or(std::path::Path::new("."));
    let path = base.join(&r.skills);
    let skills = SkillSet::load(&path)?;
    let memory = SemanticMemory::load(&MemoryConfig::default())?;
    conversation.push((r.by.clone(), r.utterance.clone()));
    let method = match r.method {
        RequestMethod::Seed => Method::Seed,
        RequestMethod::Embedding => Method::Embedding,
        RequestMethod::Fused => Method::Fused,
    };
    let embedding = match method {
        Method::Seed => None,
        _ => Some(teamtree_embed::SkillEmbedding::load(None, &skills)?),
    };
    let selection = match &embedding {
        Some(e) => e.selection(method, Aggregation::Mean),
        None => Selection::seed(Aggregation::Mean),
    };
    let choice = choose(&memory, &skills, &r.utterance, objects, &selection)?;
    let skill = skills.skills.get(choice.skill).ok_or_else(|| {
        RequestError::Dialogue(format!(
            "skill {} is not in {}",
            choice.skill,
            path.display()
        ))
    })?;
    let mut dialogue =
        RefineDialogue::new(skill, &choice.tree, std::slice::from_ref(&choice.object));
    let mut answers = r.answers.iter();
    let mut turn = dialogue.turn();
    for _ in 0..32 {
        match turn {
            Turn::Ask(q) => {
                let a = match answer.as_mut() {
                    Some(ask) => ask(&choice.tree, &r.by, &q).map_err(RequestError::Answer)?,
                    None => answers.next().cloned().unwrap_or_default(),
                };
                conversation.push(("robot".into(), q));
                conversation.push((
                    r.by.clone(),
                    if a.is_empty() {
                        "(no answer)".into()
                    } else {
                        a.clone()
                    },
                ));
                turn = dialogue.answer(&a);
            }
            Turn::Done(DialogueOutcome::Run { tree, .. }) => return Ok(tree),
            Turn::Done(other) => {
                return Err(RequestError::Dialogue(format!(
                    "the person declined: {other:?}"
                )))
            }
        }
    }
    Err(RequestError::Dialogue(
        "the refinement dialogue did not end".into(),
    ))
}
