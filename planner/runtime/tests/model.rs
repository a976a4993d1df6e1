//! An exhaustive check of the claim protocol's rules (PROTOCOL.md) on a small scope with the
//! stateright model checker: two robots after one behavior and a witness, all three voters
//! (a third robot would add a claimer, not a new kind of race); a network that
//! delays and loses any message (so every cut, one way or both, of any length, is in it);
//! discrete time in which every robot takes one step per tick (a robot's loop runs far more
//! often than the lease is long), for `horizon` ticks, in a fixed order (a message reaches a
//! later robot the same tick, an earlier one the next); a message counts as heard at the tick
//! it was sent, the earliest a voter can have heard it, so its lease on the sender runs out
//! the soonest. At most one message per sender and receiver is in flight: a newer one replaces
//! (loses) the older. A crash is not modelled
//! apart: for the others it is a robot whose messages stop, which the losses cover, and a
//! worker that stops can only help.
//!
//! The model restates the rules of `agent.rs` on this scope (vote, fence, start, claim) rather
//! than running `Agent` itself: it is the protocol that is checked, each rule as PROTOCOL.md
//! states it. Checked: no two robots ever work on the behavior at once; and, so that the check
//! is not vacuous, some robot does get to work, and the work passes to another robot after its
//! worker fenced. The same check with the fence switched off finds two robots at work.

use std::collections::BTreeSet;

use stateright::{Checker, Model, Property};

const N: usize = 3;
/// A peer not heard for more than this many ticks has expired (the smallest lease longer
/// than a round trip).
const LEASE: u8 = 2;
/// A worker stops this many ticks before a voter's lease can run out. The real margin covers
/// clock rates and the arm's stopping time, which discrete time does not have: none here.
const MARGIN: u8 = 0;
const MAJORITY: usize = 2;
/// In flight from one robot to another at most this many messages: a newer one pushes out the
/// oldest (lost).
const IN_FLIGHT: usize = 1;
/// Robot 2 is a witness: it votes and never claims.
const WITNESS: usize = 2;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Status {
    Idle,
    /// Claiming, with the seq of the first message that carried the claim.
    Claim(u8),
    /// Working on the claim of that seq.
    Work(u8),
}

/// A grant: (holder, the claim's seq; 0 for work seen under way).
type Grant = Option<(u8, u8)>;

#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Msg {
    from: u8,
    seq: u8,
    status: Status,
    grant: Grant,
    /// The highest seq of each robot this message's sender has received.
    ack: [u8; N],
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct Robot {
    /// Messages sent so far; a live robot sends one per tick, so message k went out at tick
    /// k - 1.
    seq: u8,
    status: Status,
    grant: Grant,
    /// Newest message from each peer, and when it was received.
    view: [Option<Msg>; N],
    heard: [u8; N],
    stepped: bool,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct State {
    t: u8,
    robots: Vec<Robot>,
    /// In flight: (receiver, message).
    net: BTreeSet<(u8, Msg)>,
    /// A robot that fenced while working, and whether another has worked since.
    fenced: Option<u8>,
    took_over: bool,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Action {
    /// Robot i takes the messages of `mask` (bits over what is in flight to it, in order)
    /// and steps. A message never taken is lost, so cuts of any length are here; it counts as
    /// heard when it was sent, the earliest a voter can have heard it (the soonest expiry).
    Step(u8, u8),
    Tick,
}

struct Protocol {
    horizon: u8,
    broken: Broken,
}

/// A rule taken out, to show that the check finds what it must.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Broken {
    Nothing,
    /// Rule 4: a worker never fences.
    Fence,
    /// Rule 2.1-2.2: a voter always grants the best ask, letting go of what it granted.
    HeldGrants,
}

/// Whether `m` can have reached robot `to` by its step in tick `t`: sent in an earlier tick,
/// or earlier in this one (robots step in index order; message k went out at tick k - 1).
fn arrived(m: &Msg, t: u8, to: usize) -> bool {
    m.seq <= t || (m.seq == t + 1 && (m.from as usize) < to)
}

fn live(r: &Robot, p: usize, t: u8) -> bool {
    r.view[p].is_some() && t.saturating_sub(r.heard[p]) <= LEASE
}

/// Votes robot `i` holds for its claim `seq` (or its work, `working`) from grants backed by an
/// acknowledgement of a message sent less than LEASE - MARGIN ago; its own vote counted.
fn votes(s: &State, i: usize, seq: u8, working: bool) -> usize {
    let r = &s.robots[i];
    let matches = |g: Grant| match g {
        Some((h, k)) => h as usize == i && (k == seq || working && k == 0),
        None => false,
    };
    let mut v = usize::from(matches(r.grant));
    for p in (0..N).filter(|p| *p != i) {
        let Some(m) = &r.view[p] else { continue };
        let acked = m.ack[i];
        let fresh = acked > 0 && s.t.saturating_sub(acked - 1) < LEASE - MARGIN;
        if matches(m.grant) && fresh {
            v += 1;
        }
    }
    v
}

/// What robot `v` grants now (rule 2): the grant it holds while its holder still asks for it,
/// else work it sees, else the best claim (smallest id).
fn vote(s: &State, v: usize, broken: Broken) -> Grant {
    let r = &s.robots[v];
    let mut asks: Vec<(u8, Status)> = Vec::new();
    if matches!(r.status, Status::Claim(_) | Status::Work(_)) {
        asks.push((v as u8, r.status));
    }
    for p in (0..N).filter(|p| *p != v && live(r, *p, s.t)) {
        if let Some(m) = &r.view[p] {
            if matches!(m.status, Status::Claim(_) | Status::Work(_)) {
                asks.push((p as u8, m.status));
            }
        }
    }
    if broken == Broken::HeldGrants {
        return asks
            .iter()
            .map(|(a, st)| match st {
                Status::Claim(k) => (*a, *k),
                _ => (*a, 0),
            })
            .min();
    }
    if let Some((h, k)) = r.grant {
        let still = asks
            .iter()
            .any(|(a, st)| *a == h && (matches!(st, Status::Work(_)) || *st == Status::Claim(k)));
        if still {
            return r.grant;
        }
    }
    if let Some((a, _)) = asks.iter().find(|(_, st)| matches!(st, Status::Work(_))) {
        return Some((*a, 0));
    }
    asks.iter()
        .filter_map(|(a, st)| match st {
            Status::Claim(k) => Some((*a, *k)),
            _ => None,
        })
        .min()
}

fn step(s: &mut State, i: usize, broken: Broken) {
    s.robots[i].grant = vote(s, i, broken);
    // Rule 4: fence.
    if let Status::Work(k) = s.robots[i].status {
        if broken != Broken::Fence && votes(s, i, k, true) < MAJORITY {
            s.robots[i].status = Status::Idle;
            s.fenced = Some(i as u8);
        }
    }
    // Rule 3: withdraw on a better claim or someone's work, else start on a majority.
    if let Status::Claim(k) = s.robots[i].status {
        let r = &s.robots[i];
        let lost = (0..N).filter(|p| *p != i && live(r, *p, s.t)).any(|p| {
            r.view[p].as_ref().is_some_and(|m| match m.status {
                Status::Work(_) => true,
                Status::Claim(_) => p < i,
                _ => false,
            })
        });
        if lost {
            s.robots[i].status = Status::Idle;
        } else if votes(s, i, k, false) >= MAJORITY {
            s.robots[i].status = Status::Work(k);
            if s.fenced.is_some_and(|f| f as usize != i) {
                s.took_over = true;
            }
        }
    }
    // Rule 1: claim, on the message about to go out.
    if s.robots[i].status == Status::Idle && i != WITNESS {
        let seq = s.robots[i].seq + 1;
        s.robots[i].status = Status::Claim(seq);
    }
    s.robots[i].grant = vote(s, i, broken);
    // Publish.
    let r = &mut s.robots[i];
    r.seq += 1;
    let mut ack = [0u8; N];
    for (p, a) in ack.iter_mut().enumerate() {
        *a = r.view[p].as_ref().map_or(0, |m| m.seq);
    }
    let msg = Msg {
        from: i as u8,
        seq: r.seq,
        status: r.status,
        grant: r.grant,
        ack,
    };
    r.stepped = true;
    for p in (0..N).filter(|p| *p != i) {
        let to = p as u8;
        let queued: Vec<(u8, Msg)> = s
            .net
            .iter()
            .filter(|(t2, m)| *t2 == to && m.from == i as u8)
            .cloned()
            .collect();
        if queued.len() >= IN_FLIGHT {
            if let Some(oldest) = queued.iter().min_by_key(|(_, m)| m.seq) {
                s.net.remove(oldest);
            }
        }
        s.net.insert((to, msg.clone()));
    }
}

impl Model for Protocol {
    type State = State;
    type Action = Action;

    fn init_states(&self) -> Vec<State> {
        let robot = Robot {
            seq: 0,
            status: Status::Idle,
            grant: None,
            view: [None, None, None],
            heard: [0; N],
            stepped: false,
        };
        vec![State {
            t: 0,
            robots: vec![robot; N],
            net: BTreeSet::new(),
            fenced: None,
            took_over: false,
        }]
    }

    fn actions(&self, s: &State, actions: &mut Vec<Action>) {
        for (i, r) in s.robots.iter().enumerate() {
            // In order: robot i steps once those before it have.
            if !r.stepped && s.robots[..i].iter().all(|p| p.stepped) {
                let waiting = s
                    .net
                    .iter()
                    .filter(|(to, m)| *to as usize == i && arrived(m, s.t, i))
                    .count();
                for mask in 0..(1u8 << waiting) {
                    actions.push(Action::Step(i as u8, mask));
                }
            }
        }
        let all_stepped = s.robots.iter().all(|r| r.stepped);
        if all_stepped && s.t < self.horizon {
            actions.push(Action::Tick);
        }
    }

    fn next_state(&self, last: &State, action: Action) -> Option<State> {
        let mut s = last.clone();
        match action {
            Action::Step(i, mask) => {
                // What was sent before this tick (message k went out at tick k - 1).
                let mine: Vec<(u8, Msg)> = s
                    .net
                    .iter()
                    .filter(|(to, m)| *to == i && arrived(m, s.t, i as usize))
                    .cloned()
                    .collect();
                for (k, (to, m)) in mine.into_iter().enumerate() {
                    if mask >> k & 1 == 0 {
                        continue;
                    }
                    // Older messages from the same sender would change nothing now (newest
                    // wins): they go with this one.
                    s.net
                        .retain(|(t2, x)| !(*t2 == to && x.from == m.from && x.seq <= m.seq));
                    let r = &mut s.robots[i as usize];
                    let from = m.from as usize;
                    if r.view[from].as_ref().is_none_or(|v| m.seq > v.seq) {
                        r.heard[from] = r.heard[from].max(m.seq - 1);
                        r.view[from] = Some(m);
                    }
                }
                step(&mut s, i as usize, self.broken);
            }
            Action::Tick => {
                s.t += 1;
                for r in s.robots.iter_mut() {
                    r.stepped = false;
                }
            }
        }
        Some(s)
    }

    fn properties(&self) -> Vec<Property<Self>> {
        vec![
            Property::always("no two robots work at once", |_, s: &State| {
                s.robots
                    .iter()
                    .filter(|r| matches!(r.status, Status::Work(_)))
                    .count()
                    <= 1
            }),
            Property::sometimes("a robot works", |_, s: &State| {
                s.robots.iter().any(|r| matches!(r.status, Status::Work(_)))
            }),
            Property::sometimes("the work passes on after a fence", |_, s: &State| {
                s.took_over
            }),
        ]
    }
}

/// Every choice of the messages each robot takes in each tick (any delay, any loss), for
/// `horizon` ticks, depth first (the frontier of a breadth-first search does not fit).
fn check(horizon: u8, broken: Broken) -> impl Checker<Protocol> {
    let checker = Protocol { horizon, broken }.checker().spawn_dfs().join();
    println!(
        "horizon {horizon}, {broken:?} broken: {} states",
        checker.unique_state_count()
    );
    checker
}

/// Four ticks: one robot gets to work, and never two at once (about a minute).
#[test]
fn no_two_robots_work_on_one_behavior_on_a_lossy_network() {
    let c = check(4, Broken::Nothing);
    c.assert_no_discovery("no two robots work at once");
    c.assert_any_discovery("a robot works");
}

/// A voter that moves its grant to a better claim while the first claimer works lets two
/// robots work: the check finds it.
#[test]
fn without_held_grants_the_checker_finds_two_robots_at_work() {
    let c = check(4, Broken::HeldGrants);
    c.assert_any_discovery("no two robots work at once");
}

/// Five ticks, long enough for a lease to run out: the work passes to the other robot after
/// its worker fenced, and still never two at once (77.7 M states, about 3 minutes in release:
/// `cargo test --release -p teamtree-runtime --test model -- --ignored`).
#[test]
#[ignore]
fn through_a_lease_the_work_passes_on_and_never_doubles() {
    let c = check(5, Broken::Nothing);
    c.assert_no_discovery("no two robots work at once");
    c.assert_any_discovery("the work passes on after a fence");
}

/// Without the fence, a worker cut off from the voters goes on after they gave its behavior
/// to another: the check finds two robots at work (five ticks, ignored like the one above).
#[test]
#[ignore]
fn without_the_fence_the_checker_finds_two_robots_at_work() {
    let c = check(5, Broken::Fence);
    c.assert_any_discovery("no two robots work at once");
}
