//! `teamtree run --serve`: the run as the live view's [`Feed`] sees it, paced to the wall clock
//! so a person can follow it, and what the page sends back (pause, resume, stop, answers).

use std::sync::Arc;
use std::time::{Duration, Instant};

use teamtree_hal::Time;
use teamtree_runtime::{Agent, PeerMessage, Timeline};
use teamtree_tree::{FlatTree, NodeId};
use teamtree_view::{Control, Feed, RunStatus, ViewError, ViewServer};

use super::engine::Hold;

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
}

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
            person: match people {
                [one] => one.clone(),
                _ => "the person".into(),
            },
            levels_at: Default::default(),
        })
    }

    pub fn url(&self) -> String {
        self.server.url()
    }

    pub fn token(&self) -> &str {
        &self.server.token
    }

    pub fn line(&self, at: f64, agent: &str, text: &str) {
        self.feed.line(at, agent, text);
    }

    pub fn peer_state(&self, at: Time, msg: &PeerMessage) {
        self.feed.peer_state(at.as_secs_f64(), msg);
    }

    pub fn object_status(&self, at: Time, person: &str, s: &teamtree_intent::ObjectStatus) {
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
        self.feed.ask(robot, &self.person, text);
    }

    pub fn question_closed(&self) {
        self.feed.close_question();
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
        if self.controls(t) == Hold::Stop {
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
