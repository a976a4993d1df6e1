//! `teamtree run --serve`: the run as the live view's [`Feed`] sees it, paced to the wall clock
//! so a person can follow it, and what the page sends back (pause, resume, stop, answers).

use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_hal::Time;
use teamtree_runtime::{Agent, PeerMessage, Timeline};
use teamtree_tree::{FlatTree, NodeId};
use teamtree_view::{Control, Feed, RunStatus, ViewError, ViewServer};

use super::engine::{Hold, Observer, ObserverError};
use super::report::Line;

/// How often a paused run looks at the page again.
const PAUSE_POLL: Duration = Duration::from_millis(20);

pub struct Live {
    feed: Arc<Feed>,
    server: ViewServer,
    /// Simulated seconds per wall second (0: as fast as the twin goes).
    pace: f64,
    /// Wall time and run time at the last (re)start of pacing.
    anchor: Option<(Instant, Time)>,
    paused: bool,
    answers: Vec<String>,
    /// Whom questions are put to, for the page (the one person, or "the person").
    person: String,
    /// When each agent's levels were last taken.
    levels_at: std::collections::BTreeMap<String, Time>,
    /// Answers come from the page only (`--answers page`).
    answers_from_page: bool,
    /// Progress lines also go to standard output.
    print: bool,
    /// Questions answered on the page while the run held (a fault dialogue) since the last
    /// pass: their turns, logged after the dialogue, do not open them again.
    answered_here: Vec<String>,
    /// The page said stop while the run held for an answer.
    stop_asked: bool,
    /// When each robot's joints were last shown.
    joints_at: std::collections::BTreeMap<String, Time>,
}

/// A run as the page shows it: the same hooks `teamtree run` forwards to it (a run's
/// recording and publishing are the caller's).
impl Observer for Live {
    fn line(&mut self, line: &Line) {
        if self.print {
            println!("{line}");
        }
        self.show_line(line.at, &line.agent, &line.text);
    }
    fn peer_state(&mut self, at: Time, msg: &PeerMessage) -> Result<(), ObserverError> {
        self.show_peer(at, msg);
        Ok(())
    }
    fn joint_state(
        &mut self,
        robot: &str,
        s: &teamtree_hal::JointState,
    ) -> Result<(), ObserverError> {
        let due = self
            .joints_at
            .get(robot)
            .is_none_or(|at| s.stamp >= *at + JOINTS_EVERY);
        if due {
            self.joints_at.insert(robot.to_string(), s.stamp);
            let positions: Vec<(String, f64)> = s
                .names
                .iter()
                .cloned()
                .zip(s.positions.iter().copied())
                .collect();
            self.feed.joints(s.stamp.as_secs_f64(), &positions);
        }
        Ok(())
    }
    fn object_status(
        &mut self,
        at: Time,
        person: &str,
        s: &teamtree_intent::ObjectStatus,
    ) -> Result<(), ObserverError> {
        self.show_object(at, person, s);
        Ok(())
    }
    fn agent_ticked(&mut self, t: Time, agent: &Agent, changes: &[(Time, NodeId, Timeline)]) {
        Live::agent_ticked(self, t, agent, changes);
    }
    fn hold(&mut self, t: Time) -> Hold {
        Live::hold(self, t)
    }
    fn answers(&mut self) -> Vec<String> {
        self.take_answers()
    }
    fn question(&mut self, robot: &str, text: &str) {
        Live::question(self, robot, text);
    }
    fn question_closed(&mut self) {
        Live::question_closed(self);
    }
    fn answers_elsewhere(&self) -> bool {
        self.answers_from_page
    }
    fn wait_for_answer(
        &mut self,
        robot: &str,
        question: &str,
        patience: Duration,
    ) -> Option<String> {
        Live::wait_for_answer(self, robot, question, patience)
    }
    fn wants_pictures(&self) -> bool {
        true
    }
    fn picture(&mut self, at: Time, camera: &str, png: &[u8]) {
        self.feed.picture(at.as_secs_f64(), camera, png.to_vec());
    }
}

fn person_of(people: &[String]) -> String {
    match people {
        [one] => one.clone(),
        _ => "the person".into(),
    }
}

/// How often (run time) a robot's joints are shown.
const JOINTS_EVERY: Duration = Duration::from_millis(250);

/// How often (run time) the agents' activation levels are taken for the page.
const LEVELS_EVERY: Duration = Duration::from_millis(500);

impl Live {
    pub fn start(
        tree: Arc<FlatTree>,
        addr: std::net::SocketAddr,
        allow_remote: bool,
        pace: f64,
        people: &[String],
    ) -> Result<Live, ViewError> {
        let feed = Feed::new(tree);
        let server = ViewServer::start(feed.clone(), addr, allow_remote)?;
        Ok(Live {
            feed,
            server,
            pace,
            anchor: None,
            paused: false,
            answers: Vec::new(),
            person: person_of(people),
            levels_at: Default::default(),
            answers_from_page: false,
            print: false,
            answered_here: Vec::new(),
            stop_asked: false,
            joints_at: Default::default(),
        })
    }

    /// Answers come from the page only: the simulated people keep quiet.
    pub fn answers_from_page(mut self, yes: bool) -> Live {
        self.answers_from_page = yes;
        self
    }

    /// Progress lines also go to standard output (a run that has no console of its own).
    pub fn printing(mut self, yes: bool) -> Live {
        self.print = yes;
        self
    }

    /// Whom the run's questions are put to (the people are known once the scenario is).
    pub fn set_people(&mut self, people: &[String]) {
        self.person = person_of(people);
    }

    pub fn url(&self) -> String {
        self.server.url()
    }

    pub fn token(&self) -> &str {
        &self.server.token
    }

    fn show_line(&self, at: f64, agent: &str, text: &str) {
        self.feed.line(at, agent, text);
    }

    fn show_peer(&self, at: Time, msg: &PeerMessage) {
        self.feed.peer_state(at.as_secs_f64(), msg);
    }

    fn show_object(&self, at: Time, person: &str, s: &teamtree_intent::ObjectStatus) {
        self.feed.object_status(teamtree_view::ObjectRow {
            person: person.to_string(),
            object: s.object.clone(),
            sim_score: s.sim_score,
            chance: s.chance,
            started: s.started,
            done: s.done,
            t: at.as_secs_f64(),
        });
    }

    /// What an agent sees after its tick: the behaviors it finds eligible, and (at most every
    /// [`LEVELS_EVERY`] of run time) every node's activation level and potential.
    pub fn agent_ticked(&mut self, t: Time, agent: &Agent, changes: &[(Time, NodeId, Timeline)]) {
        let name = agent.id().as_str();
        if !changes.is_empty() {
            let eligible: Vec<usize> = self
                .feed
                .tree()
                .behaviors
                .iter()
                .filter(|b| agent.timeline_state(**b) == Timeline::Active)
                .map(|b| b.index())
                .collect();
            self.feed.eligible(name, eligible);
        }
        let due = self
            .levels_at
            .get(name)
            .is_none_or(|at| t >= *at + LEVELS_EVERY);
        if due {
            let levels = (0..self.feed.tree().len())
                .map(|i| {
                    let s = agent.node_state(NodeId(i as u32));
                    [s.activation_level, s.activation_potential]
                })
                .collect();
            self.feed.set_levels(name, levels);
            self.levels_at.insert(name.to_string(), t);
        }
    }

    pub fn question(&self, robot: &str, text: &str) {
        if !self.answered_here.iter().any(|q| q == text) {
            self.feed.ask(robot, &self.person, text);
        }
    }

    /// Put `question` on the page and wait for its answer, at most `patience` of run time at
    /// the run's pace (the wall clock while paused does not count). A stop ends the wait and,
    /// at the next pass, the run.
    pub fn wait_for_answer(
        &mut self,
        robot: &str,
        question: &str,
        patience: Duration,
    ) -> Option<String> {
        let id = self.feed.ask(robot, &self.person, question);
        let wall = if self.pace > 0.0 {
            patience.as_secs_f64() / self.pace
        } else {
            patience.as_secs_f64()
        };
        let mut until = Instant::now() + Duration::from_secs_f64(wall);
        // The run's clock stood still meanwhile: pacing starts again from here.
        self.anchor = None;
        loop {
            for c in self.feed.take_controls() {
                match c {
                    Control::Answer {
                        question: q, text, ..
                    } if q == id => {
                        self.feed.close_question();
                        self.answered_here.push(question.to_string());
                        return Some(text);
                    }
                    Control::Answer { .. } => {}
                    Control::Pause => {
                        self.paused = true;
                        self.feed.set_status(RunStatus::Paused, 0.0);
                    }
                    Control::Resume => {
                        self.paused = false;
                        until = Instant::now() + Duration::from_secs_f64(wall);
                        self.feed.set_status(RunStatus::Running, 0.0);
                    }
                    Control::Stop => {
                        self.stop_asked = true;
                        self.feed.set_status(RunStatus::Stopped, 0.0);
                        return None;
                    }
                }
            }
            if !self.paused && Instant::now() >= until {
                return None;
            }
            std::thread::sleep(PAUSE_POLL);
        }
    }

    pub fn question_closed(&self) {
        self.feed.close_question();
    }

    /// Show another tree (what a skill's refinement made, a learned tree offered).
    pub fn show_tree(&self, tree: Arc<FlatTree>) {
        self.feed.show_tree(tree);
    }

    /// Put `question` to `person` on the page before anything runs (a request's refinement,
    /// the confirmation of a learned tree) and wait for the page's answer. A pause on the page
    /// only shows; a stop is an error.
    pub fn ask(&mut self, robot: &str, person: &str, question: &str) -> Result<String, String> {
        self.feed.line(0.0, robot, question);
        let id = self.feed.ask(robot, person, question);
        loop {
            for c in self.feed.take_controls() {
                match c {
                    Control::Answer { question, text, .. } if question == id => {
                        self.feed.close_question();
                        self.feed.line(0.0, person, &text);
                        return Ok(text);
                    }
                    Control::Stop => {
                        self.feed.set_status(RunStatus::Stopped, 0.0);
                        return Err(format!(
                            "stopped from the live view while asking \"{question}\""
                        ));
                    }
                    Control::Pause => self.feed.set_status(RunStatus::Paused, 0.0),
                    Control::Resume => self.feed.set_status(RunStatus::Running, 0.0),
                    Control::Answer { .. } => {}
                }
            }
            std::thread::sleep(PAUSE_POLL);
        }
    }

    pub fn take_answers(&mut self) -> Vec<String> {
        std::mem::take(&mut self.answers)
    }

    /// Apply what the page sent; `Stop` wins.
    fn controls(&mut self, t: Time) -> Hold {
        for c in self.feed.take_controls() {
            match c {
                Control::Pause => {
                    self.paused = true;
                    self.feed.set_status(RunStatus::Paused, t.as_secs_f64());
                }
                Control::Resume => {
                    self.paused = false;
                    self.anchor = None;
                    self.feed.set_status(RunStatus::Running, t.as_secs_f64());
                }
                Control::Stop => {
                    self.feed.set_status(RunStatus::Stopped, t.as_secs_f64());
                    return Hold::Stop;
                }
                Control::Answer { text, .. } => {
                    self.feed.close_question();
                    self.answers.push(text);
                }
            }
        }
        Hold::Go
    }

    /// Before the run goes past `t`: the page's controls, a pause, and the pace.
    pub fn hold(&mut self, t: Time) -> Hold {
        self.answered_here.clear();
        if self.stop_asked || self.controls(t) == Hold::Stop {
            return Hold::Stop;
        }
        while self.paused {
            std::thread::sleep(PAUSE_POLL);
            if self.controls(t) == Hold::Stop {
                return Hold::Stop;
            }
        }
        self.feed.clock(t.as_secs_f64());
        if self.pace > 0.0 {
            let (wall, at) = *self.anchor.get_or_insert((Instant::now(), t));
            let due =
                wall + Duration::from_secs_f64(t.saturating_sub(at).as_secs_f64() / self.pace);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        Hold::Go
    }

    /// The run is over: the page says how, and stays up `linger` (or until stopped from it).
    pub fn finish(&mut self, completed: bool, t: f64, linger: Duration) {
        if self.feed.status() != RunStatus::Stopped {
            let status = if completed {
                RunStatus::Finished
            } else {
                RunStatus::Stopped
            };
            self.feed.set_status(status, t);
        }
        let until = Instant::now() + linger;
        while Instant::now() < until {
            if self.feed.take_controls().contains(&Control::Stop) {
                break;
            }
            std::thread::sleep(PAUSE_POLL * 5);
        }
    }
}
