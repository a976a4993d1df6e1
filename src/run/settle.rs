//! Faults of a run, settled once every member has ticked (seed 3.3): an unreachable object
//! goes to another arm that can reach it; otherwise the robot asks a person, whose policy
//! answers, and the resolution decides who finishes: robot_retry (the robot pauses the
//! behavior and tries it again later; the person puts a moved object back first),
//! human_finish (the person does it), robot_finish (the person brings an out-of-reach object
//! within reach, the robot finishes), collab_finish (the person nudges it onto its target).
//! An object retried [`teamtree_intent::MAX_RETRIES`] times goes to the person.

use std::collections::BTreeMap;
use std::time::Duration;

use teamtree_executor::{ArmExecutor, PLACED_WITHIN};
use teamtree_hal::Time;
use teamtree_intent::{Fault, FaultKind as SeedFault, FaultResolution, MAX_RETRIES};
use teamtree_sim::{Point, Twin};
use teamtree_tree::NodeId;

use super::error::RunError;
use super::faults::{settle_fault, Settled};
use super::log::Log;
use super::person::{Errand, ErrandKind};
use super::report::FaultReport;
use super::seat::Seat;
use super::voice::Voice;

/// A robot waits this long after robot_retry before it takes the behavior again.
pub const RETRY_AFTER: Duration = Duration::from_secs(3);

/// What settling a fault needs to know about the task.
pub struct FaultCx<'a> {
    pub twin: &'a dyn Twin,
    pub targets: &'a BTreeMap<String, Point>,
    /// Where each object stood at the start ("its original position").
    pub starts: &'a BTreeMap<String, Point>,
    pub voice: &'a Voice,
}

/// What the run keeps about its faults.
#[derive(Default)]
pub struct FaultBook {
    pub reports: Vec<FaultReport>,
    /// robot_retry: (when, robot seat, behavior) its potential comes back.
    pub retries: Vec<(Time, usize, NodeId)>,
    /// Faults settled so far, with their resolutions.
    pub history: Vec<(Fault, FaultResolution)>,
}

impl FaultBook {
    fn retried(&self, object: &str) -> usize {
        self.history
            .iter()
            .filter(|(f, r)| f.object == object && *r == FaultResolution::RobotRetry)
            .count()
    }
}

pub fn fault_word(k: SeedFault) -> &'static str {
    match k {
        SeedFault::Missed => "missed",
        SeedFault::Dropped => "dropped",
        SeedFault::Unreachable => "unreachable",
        SeedFault::Positioning => "positioning",
    }
}

fn dist(a: Point, b: Point) -> f64 {
    teamtree_hal::distance(a, b)
}

/// Settle the faults `raised` this tick: (robot seat, behavior, fault).
pub fn settle_raised(
    raised: Vec<(usize, NodeId, Fault)>,
    seats: &mut [Seat],
    cx: &FaultCx,
    log: &mut Log,
    book: &mut FaultBook,
    t: Time,
) -> Result<(), RunError> {
    for (ri, node, fault) in raised {
        let report = settle_one(ri, node, &fault, seats, cx, log, book, t)?;
        book.reports.push(report);
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn settle_one(
    ri: usize,
    node: NodeId,
    fault: &Fault,
    seats: &mut [Seat],
    cx: &FaultCx,
    log: &mut Log,
    book: &mut FaultBook,
    t: Time,
) -> Result<FaultReport, RunError> {
    let robot = seats[ri].id().to_string();
    let what = format!(
        "{} the {}: {}",
        fault_word(fault.kind),
        fault.object,
        fault.detail
    );
    log.say(t, &robot, format!("FAULT: {what}"));
    seats[ri].member.agent.fail(node, &what, t);
    let mut report = FaultReport {
        at: t.as_secs_f64(),
        agent: robot.clone(),
        what,
        resolution: None,
    };
    let (Some(target), Ok(now_at)) = (
        cx.targets.get(&fault.object).copied(),
        cx.twin.object(&fault.object),
    ) else {
        return Ok(report);
    };
    if fault.kind == SeedFault::Unreachable {
        seats[ri].member.agent.set_potential(node, 0.0);
        if let Some(other) = other_arm(seats, ri, now_at, target) {
            log.say(t, &robot, format!("leaves the {} to {other}", fault.object));
            report.resolution = Some(format!("another arm ({other})"));
            return Ok(report);
        }
    }
    let Some(pi) = seats.iter().position(|m| m.alive && m.person().is_some()) else {
        report.resolution = nobody_to_ask(ri, node, fault, seats, log, book, t);
        return Ok(report);
    };
    let Some(spec) = seats[pi].person().map(|p| p.spec.clone()) else {
        return Ok(report);
    };
    // Answers from the page: the dialogue waits for them there (the run holds meanwhile).
    let from_page = log.observer.answers_elsewhere();
    let observer = &mut *log.observer;
    let mut wait = |question: &str, patience: std::time::Duration| {
        observer.wait_for_answer(&robot, question, patience)
    };
    let elsewhere: Option<&mut super::faults::Elsewhere<'_>> =
        if from_page { Some(&mut wait) } else { None };
    let settled = settle_fault(
        fault,
        &robot,
        &spec,
        cx.voice,
        t,
        &mut book.history,
        elsewhere,
    )?;
    let res = settled.resolution;
    let last = settled.turns.len().saturating_sub(1);
    for (i, (who, text, heard)) in settled.turns.iter().enumerate() {
        let end = (i == last).then(|| res.as_str().to_string());
        log.turn(t, "fault", who, text, heard.as_deref(), &fault.object, end)?;
    }
    report.resolution = Some(res.as_str().to_string());
    log.say(t, &robot, format!("fault settled: {}", res.as_str()));
    // The robot leaves the behavior alone until the resolution says otherwise.
    seats[ri].member.agent.set_potential(node, 0.0);
    let errand = |kind, to| Errand {
        kind,
        node,
        robot: robot.clone(),
        object: fault.object.clone(),
        to,
    };
    let handover = match (seats[ri].arm(), res) {
        (Some(r), FaultResolution::RobotFinish) => {
            handover_point(r, cx.twin, r.shoulder_y(), now_at, target)
        }
        _ => None,
    };
    let said_yes = said_yes(&settled, &spec.name);
    // "I will try picking it up later", or the person brings it within reach: the robot
    // finishes it, and the person is not waited for.
    if res == FaultResolution::RobotRetry || handover.is_some() {
        seats[ri].member.agent.keep_for_self(node);
    }
    let Some(p) = seats[pi].person_mut() else {
        return Ok(report);
    };
    match res {
        FaultResolution::RobotRetry => {
            book.retries.push((t + RETRY_AFTER, ri, node));
            let start = cx.starts.get(&fault.object).copied();
            if let Some(s) = start.filter(|s| said_yes && dist(*s, now_at) > PLACED_WITHIN) {
                p.ask_errand(errand(ErrandKind::PutBack, s));
            }
        }
        FaultResolution::HumanFinish => {
            p.assigned.insert(node);
        }
        FaultResolution::RobotFinish => match handover {
            Some(h) => p.ask_errand(errand(ErrandKind::HandOver, h)),
            None => {
                log.say(
                    t,
                    &robot,
                    format!(
                        "finds no place within its reach for the {}: the person places it",
                        fault.object
                    ),
                );
                p.assigned.insert(node);
            }
        },
        FaultResolution::CollabFinish => p.ask_errand(errand(ErrandKind::Nudge, target)),
    }
    Ok(report)
}

fn said_yes(settled: &Settled, person: &str) -> bool {
    settled
        .turns
        .iter()
        .any(|(w, x, _)| w == person && x == "yes")
}

/// Another live arm that can take the object from where it is to its target.
fn other_arm(seats: &[Seat], ri: usize, from: Point, target: Point) -> Option<String> {
    seats.iter().enumerate().find_map(|(i, m)| match m.arm() {
        Some(r) if i != ri && m.alive && r.can_plan(from, target) => Some(m.id().to_string()),
        _ => None,
    })
}

/// Nobody to ask: try again later (an unreachable object stays out of reach), at most
/// [`MAX_RETRIES`] times. The resolution for the report.
fn nobody_to_ask(
    ri: usize,
    node: NodeId,
    fault: &Fault,
    seats: &mut [Seat],
    log: &mut Log,
    book: &mut FaultBook,
    t: Time,
) -> Option<String> {
    if fault.kind == SeedFault::Unreachable {
        return None;
    }
    seats[ri].member.agent.set_potential(node, 0.0);
    let tried = book.retried(&fault.object);
    if tried >= MAX_RETRIES {
        let robot = seats[ri].id().to_string();
        log.say(
            t,
            &robot,
            format!(
                "gives the {} up after {tried} tries: nobody to ask",
                fault.object
            ),
        );
        return Some(format!("given up after {tried} tries"));
    }
    book.retries.push((t + RETRY_AFTER, ri, node));
    book.history
        .push((fault.clone(), FaultResolution::RobotRetry));
    Some("robot_retry (nobody to ask)".into())
}

/// A point on the way from `from` towards the robot's shoulder that `robot` can take the
/// object from and still place it at `target`: where a person hands it over.
fn handover_point(
    robot: &ArmExecutor,
    twin: &dyn Twin,
    side_y: f64,
    from: Point,
    target: Point,
) -> Option<Point> {
    let o = twin.table_origin();
    // The shoulder in the table frame (the table's pose is a translation from the base).
    let shoulder = [-o[0], side_y - o[1]];
    (1..=8).map(|k| f64::from(k) / 9.0).find_map(|f| {
        let p = [
            from[0] + f * (shoulder[0] - from[0]),
            from[1] + f * (shoulder[1] - from[1]),
            from[2],
        ];
        robot.can_plan(p, target).then_some(p)
    })
}
