//! Schedules of a tree's behaviors over a team of workers with known durations.
//!
//! Two uses, one model:
//! - **the yardstick** ([`best`]): the shortest makespan the same agents could reach, by
//!   branch and bound over every OR/SKILL choice, assignment and order (exact up to
//!   [`EXACT_JOBS`] behaviors within a search budget; beyond, the best schedule found and a
//!   lower bound). A benchmark, not a scheduler the team obeys.
//! - **the robots' rollouts** ([`greedy_choosing`]; [`greedy`] without preferences): a list
//!   schedule (each step, the ready behavior and worker that finish earliest, where a worker
//!   with a preference, a person, takes its own pick when free) of what is left, which a
//!   robot's time-aware allocation runs once per option it weighs (see `allocation.rs`).
//!
//! The model: each behavior is done once by one worker, a worker does one behavior at a time,
//! the children of a THEN in order (every behavior under child k before any under child k+1),
//! AND children in any order, one child of each OR and SKILL. A behavior's duration may depend
//! on the worker's previous behavior (a hand reaches from where it last let go). WHILE (a HOLD
//! that lasts as long as its siblings) is not modelled: such trees are refused.
//!
//! Times are kept in whole milliseconds inside, so that equal start times compare equal and
//! the search's symmetry cut (below) is exact.

use std::collections::BTreeMap;

use teamtree_tree::{FlatKind, FlatTree, Goal, NodeId};

use crate::RuntimeError;

/// Largest number of behaviors [`best`] searches exhaustively.
pub const EXACT_JOBS: usize = 16;
/// Most OR/SKILL combinations [`best`] tries one by one; beyond, it takes the one with the
/// least work and says the result is not exact.
pub const MAX_SELECTIONS: usize = 256;
/// Search nodes [`best`] expands (over all selections) before it gives up exactness.
pub const SEARCH_BUDGET: u64 = 2_000_000;

/// How long `worker` takes for `node` when its previous behavior was `after` (`None`: it starts
/// from where it is now); `None` if it cannot do it at all.
pub type Durations<'a> = dyn Fn(usize, NodeId, Option<NodeId>) -> Option<f64> + 'a;

/// What the schedule starts from.
pub struct Problem<'a> {
    pub tree: &'a FlatTree,
    /// Behaviors already done (index into `tree.behaviors`' nodes by node id).
    pub done: &'a dyn Fn(NodeId) -> bool,
    /// The branch already taken at an OR or SKILL node, if one is.
    pub choice: &'a dyn Fn(NodeId) -> Option<usize>,
    /// Per worker: when it is free (seconds from now) and its previous behavior.
    pub workers: Vec<WorkerStart>,
    /// Behaviors under way: who does them and when they end (seconds from now).
    pub under_way: Vec<(NodeId, usize, f64)>,
    pub durations: &'a Durations<'a>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkerStart {
    pub free_at: f64,
    pub after: Option<NodeId>,
    /// A worker idle this long before a step is back where it starts from (a person's hand
    /// back at rest): the step takes its duration with no previous behavior. `None`: it stays
    /// where it is.
    pub home_after: Option<f64>,
}

impl WorkerStart {
    pub const NOW: WorkerStart = WorkerStart {
        free_at: 0.0,
        after: None,
        home_after: None,
    };
}

/// One behavior in a schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slot {
    pub node: NodeId,
    pub worker: usize,
    pub start: f64,
    pub end: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// When the last behavior ends (seconds from the start).
    pub makespan: f64,
    /// In order of start.
    pub slots: Vec<Slot>,
    /// The makespan is proven the shortest the model allows.
    pub exact: bool,
    /// No schedule is shorter than this (equal to `makespan` when exact).
    pub lower_bound: f64,
}

impl Schedule {
    /// Time each worker spends without work before the makespan.
    pub fn idle(&self, workers: usize) -> Vec<f64> {
        let mut busy = vec![0.0; workers];
        for s in &self.slots {
            if s.worker < workers {
                busy[s.worker] += s.end - s.start;
            }
        }
        busy.iter().map(|b| (self.makespan - b).max(0.0)).collect()
    }
}

fn ms(s: f64) -> u64 {
    (s.max(0.0) * 1e3).round() as u64
}
fn secs(ms: u64) -> f64 {
    ms as f64 / 1e3
}

/// The behaviors and precedences of one OR/SKILL selection, with every duration in ms.
struct Instance {
    nodes: Vec<NodeId>,
    /// Jobs that must end before each job starts (indices into `nodes`, all smaller).
    preds: Vec<Vec<usize>>,
    /// dur[w][j][p]: worker w on job j after job p (p = nodes.len(): its start `after`;
    /// nodes.len() + 1: from where it starts, no previous behavior).
    dur: Vec<Vec<Vec<Option<u64>>>>,
    min_dur: Vec<u64>,
    /// min_dur of the job plus the longest chain of min_dur after it.
    tail: Vec<u64>,
    ready: Vec<u64>,
    /// Per worker, the job index it did last (`nodes.len()`: none of these).
    last: Vec<usize>,
    /// Jobs fixed in advance (under way): (job, worker, end).
    fixed: Vec<(usize, usize, u64)>,
    /// Per worker, its previous behavior at the start (`WorkerStart::after`).
    after: Vec<Option<NodeId>>,
    /// Per worker, `WorkerStart::home_after` in ms.
    home: Vec<Option<u64>>,
}

impl Instance {
    fn new(p: &Problem, nodes: Vec<NodeId>) -> Result<Instance, RuntimeError> {
        let preds = precedences(p.tree, &nodes);
        let n = nodes.len();
        let index: BTreeMap<NodeId, usize> =
            nodes.iter().enumerate().map(|(i, b)| (*b, i)).collect();
        let mut dur = Vec::with_capacity(p.workers.len());
        for (w, start) in p.workers.iter().enumerate() {
            let mut per_job = Vec::with_capacity(n);
            for &b in &nodes {
                let mut row: Vec<Option<u64>> = nodes
                    .iter()
                    .map(|&prev| (p.durations)(w, b, Some(prev)).map(ms))
                    .collect();
                row.push((p.durations)(w, b, start.after).map(ms));
                row.push((p.durations)(w, b, None).map(ms));
                per_job.push(row);
            }
            dur.push(per_job);
        }
        let fixed: Vec<(usize, usize, u64)> = p
            .under_way
            .iter()
            .filter_map(|(b, w, end)| index.get(b).map(|j| (*j, *w, ms(*end))))
            .collect();
        let mut min_dur = vec![u64::MAX; n];
        for (j, m) in min_dur.iter_mut().enumerate() {
            if fixed.iter().any(|f| f.0 == j) {
                *m = 0;
                continue;
            }
            for per_job in &dur {
                if let Some(d) = per_job[j].iter().flatten().min() {
                    *m = (*m).min(*d);
                }
            }
            if *m == u64::MAX {
                return Err(RuntimeError::Config {
                    what: format!("nobody in the team can do {}", p.tree.label(nodes[j])),
                });
            }
        }
        let mut tail = min_dur.clone();
        for j in (0..n).rev() {
            for &q in &preds[j] {
                tail[q] = tail[q].max(min_dur[q] + tail[j]);
            }
        }
        let mut ready: Vec<u64> = p.workers.iter().map(|w| ms(w.free_at)).collect();
        let mut last = vec![n; p.workers.len()];
        for &(j, w, end) in &fixed {
            if w < ready.len() {
                ready[w] = ready[w].max(end);
                last[w] = j;
            }
        }
        Ok(Instance {
            nodes,
            preds,
            dur,
            min_dur,
            tail,
            ready,
            last,
            fixed,
            after: p.workers.iter().map(|w| w.after).collect(),
            home: p.workers.iter().map(|w| w.home_after.map(ms)).collect(),
        })
    }

    /// Worker `w` on job `j` after job index `after`, having been idle `idle` ms before it.
    fn duration(&self, w: usize, j: usize, after: usize, idle: u64) -> Option<u64> {
        let home = self.home[w].is_some_and(|h| idle >= h);
        self.dur[w][j][if home { self.nodes.len() + 1 } else { after }]
    }

    /// The behavior worker `w` did before, given the job index it did last and how long it
    /// has been idle (`None` once it is back where it starts from).
    fn previous(&self, w: usize, last: usize, idle: u64) -> Option<NodeId> {
        if self.home[w].is_some_and(|h| idle >= h) {
            return None;
        }
        self.nodes.get(last).copied().or(self.after[w])
    }
}

/// For each job, the jobs that must end first: at every THEN above it, the jobs under the
/// nearest earlier child that has any.
fn precedences(tree: &FlatTree, nodes: &[NodeId]) -> Vec<Vec<usize>> {
    let end = subtree_ends(tree);
    let jobs_in = |c: NodeId| -> Vec<usize> {
        nodes
            .iter()
            .enumerate()
            .filter(|(_, b)| b.0 >= c.0 && (b.0 as usize) < end[c.index()])
            .map(|(j, _)| j)
            .collect()
    };
    let mut preds = vec![Vec::new(); nodes.len()];
    for (j, &b) in nodes.iter().enumerate() {
        let mut cur = b;
        while let Some(parent) = tree.node(cur).parent {
            if tree.node(parent).goal() == Some(Goal::Then) {
                let siblings = &tree.node(parent).children;
                let k = tree.node(cur).child_index;
                if let Some(earlier) = siblings[..k]
                    .iter()
                    .rev()
                    .map(|c| jobs_in(*c))
                    .find(|v| !v.is_empty())
                {
                    preds[j].extend(earlier);
                }
            }
            cur = parent;
        }
        preds[j].sort_unstable();
        preds[j].dedup();
    }
    preds
}

/// The child of an OR or SKILL that is already chosen: the branch `choice` gives, else the one
/// with a behavior under way (whoever started it chose that branch).
fn chosen_child(p: &Problem, id: NodeId) -> Option<NodeId> {
    let children = &p.tree.node(id).children;
    if let Some(c) = (p.choice)(id).and_then(|k| children.get(k)) {
        return Some(*c);
    }
    if p.under_way.is_empty() {
        return None;
    }
    let end = subtree_ends(p.tree);
    children.iter().copied().find(|c| {
        let inside = c.index()..end[c.index()];
        p.under_way
            .iter()
            .any(|(b, _, _)| inside.contains(&b.index()))
    })
}

/// One past the last node of each node's subtree (pre-order).
fn subtree_ends(tree: &FlatTree) -> Vec<usize> {
    let n = tree.len();
    let mut end: Vec<usize> = (1..=n).collect();
    for i in (0..n).rev() {
        if let Some(p) = tree.node(NodeId(i as u32)).parent {
            end[p.index()] = end[p.index()].max(end[i]);
        }
    }
    end
}

/// Every OR/SKILL selection of the behaviors still to do (at most `cap`; `None` beyond).
fn selections(
    p: &Problem,
    id: NodeId,
    cap: usize,
) -> Result<Option<Vec<Vec<NodeId>>>, RuntimeError> {
    let node = p.tree.node(id);
    match &node.kind {
        FlatKind::Behavior(_) => Ok(Some(if (p.done)(id) {
            vec![vec![]]
        } else {
            vec![vec![id]]
        })),
        FlatKind::Goal(Goal::While) => Err(RuntimeError::Config {
            what: format!(
                "{} holds while its siblings work: schedules do not model WHILE",
                p.tree.label(id)
            ),
        }),
        FlatKind::Goal(g @ (Goal::Or | Goal::Skill)) => {
            if *g == Goal::Or && node.children.iter().any(|c| all_done(p, *c)) {
                return Ok(Some(vec![vec![]]));
            }
            if let Some(c) = chosen_child(p, id) {
                return selections(p, c, cap);
            }
            let mut out = Vec::new();
            for c in &node.children {
                let Some(v) = selections(p, *c, cap)? else {
                    return Ok(None);
                };
                out.extend(v);
                if out.len() > cap {
                    return Ok(None);
                }
            }
            Ok(Some(out))
        }
        FlatKind::Goal(Goal::Then | Goal::And) => {
            let mut out: Vec<Vec<NodeId>> = vec![vec![]];
            for c in &node.children {
                let Some(v) = selections(p, *c, cap)? else {
                    return Ok(None);
                };
                if out.len() * v.len() > cap {
                    return Ok(None);
                }
                out = out
                    .iter()
                    .flat_map(|a| {
                        v.iter().map(move |b| {
                            let mut x = a.clone();
                            x.extend(b);
                            x
                        })
                    })
                    .collect();
            }
            Ok(Some(out))
        }
    }
}

fn all_done(p: &Problem, id: NodeId) -> bool {
    let n = p.tree.node(id);
    match n.goal() {
        None => (p.done)(id),
        Some(Goal::Or) => n.children.iter().any(|c| all_done(p, *c)),
        Some(Goal::Skill) => (p.choice)(id)
            .and_then(|k| n.children.get(k))
            .is_some_and(|c| all_done(p, *c)),
        Some(_) => n.children.iter().all(|c| all_done(p, *c)),
    }
}

/// One selection when there are too many: at each open OR/SKILL, the child with the least
/// work (sum of each behavior's shortest duration).
fn least_work(p: &Problem, id: NodeId) -> Result<Vec<NodeId>, RuntimeError> {
    let node = p.tree.node(id);
    match &node.kind {
        FlatKind::Behavior(_) => Ok(if (p.done)(id) { vec![] } else { vec![id] }),
        FlatKind::Goal(Goal::While) => selections(p, id, 0).map(|_| vec![]),
        FlatKind::Goal(g @ (Goal::Or | Goal::Skill)) => {
            if *g == Goal::Or && node.children.iter().any(|c| all_done(p, *c)) {
                return Ok(vec![]);
            }
            if let Some(c) = chosen_child(p, id) {
                return least_work(p, c);
            }
            let mut best: Option<(f64, Vec<NodeId>)> = None;
            for c in &node.children {
                let v = least_work(p, *c)?;
                let work: f64 = v.iter().map(|b| shortest(p, *b)).sum();
                if best.as_ref().is_none_or(|(w, _)| work < *w) {
                    best = Some((work, v));
                }
            }
            Ok(best.map(|(_, v)| v).unwrap_or_default())
        }
        FlatKind::Goal(_) => {
            let mut v = Vec::new();
            for c in &node.children {
                v.extend(least_work(p, *c)?);
            }
            Ok(v)
        }
    }
}

fn shortest(p: &Problem, b: NodeId) -> f64 {
    (0..p.workers.len())
        .filter_map(|w| (p.durations)(w, b, None))
        .fold(f64::INFINITY, f64::min)
}

/// The state of a partial schedule.
#[derive(Clone)]
struct Partial {
    placed: Vec<bool>,
    end: Vec<u64>,
    ready: Vec<u64>,
    last: Vec<usize>,
    /// Start and job of the latest-starting job placed (the search places jobs in order of
    /// start, ties in order of job index: every semi-active schedule is reached exactly once).
    last_start: u64,
    last_job: Option<usize>,
    makespan: u64,
    slots: Vec<(usize, usize, u64, u64)>,
    left: usize,
}

impl Partial {
    fn new(inst: &Instance) -> Partial {
        let n = inst.nodes.len();
        let mut s = Partial {
            placed: vec![false; n],
            end: vec![0; n],
            ready: inst.ready.clone(),
            last: inst.last.clone(),
            last_start: 0,
            last_job: None,
            makespan: 0,
            slots: Vec::new(),
            left: n,
        };
        // Two teammates may be on one behavior (a collision not settled yet): it is done when
        // the first of them ends.
        for &(j, _, end) in &inst.fixed {
            if s.placed[j] {
                s.end[j] = s.end[j].min(end);
                continue;
            }
            s.placed[j] = true;
            s.end[j] = end;
            s.left -= 1;
        }
        s.makespan = inst.fixed.iter().map(|f| s.end[f.0]).max().unwrap_or(0);
        s
    }

    fn ready_at(&self, inst: &Instance, j: usize) -> Option<u64> {
        let mut t = 0;
        for &q in &inst.preds[j] {
            if !self.placed[q] {
                return None;
            }
            t = t.max(self.end[q]);
        }
        Some(t)
    }

    /// Every (job, worker, start, end) that may come next.
    fn options(&self, inst: &Instance, ordered: bool) -> Vec<(usize, usize, u64, u64)> {
        let mut v = Vec::new();
        for j in (0..inst.nodes.len()).filter(|j| !self.placed[*j]) {
            let Some(r) = self.ready_at(inst, j) else {
                continue;
            };
            for w in 0..inst.ready.len() {
                let start = r.max(self.ready[w]);
                let Some(d) = inst.duration(w, j, self.last[w], start - self.ready[w]) else {
                    continue;
                };
                if ordered && (start, Some(j)) <= (self.last_start, self.last_job) {
                    continue;
                }
                v.push((j, w, start, start + d));
            }
        }
        v
    }

    fn place(&mut self, (j, w, start, end): (usize, usize, u64, u64)) {
        self.placed[j] = true;
        self.end[j] = end;
        self.ready[w] = end;
        self.last[w] = j;
        self.last_start = start;
        self.last_job = Some(j);
        self.makespan = self.makespan.max(end);
        self.slots.push((j, w, start, end));
        self.left -= 1;
    }

    /// No completion of this partial schedule ends before this.
    fn bound(&self, inst: &Instance) -> u64 {
        let mut lb = self.makespan;
        let mut need = 0u64;
        for j in (0..inst.nodes.len()).filter(|j| !self.placed[*j]) {
            let after_preds = inst.preds[j]
                .iter()
                .filter(|q| self.placed[**q])
                .map(|q| self.end[*q])
                .max()
                .unwrap_or(0);
            lb = lb.max(after_preds.max(self.last_start) + inst.tail[j]);
            need += inst.min_dur[j];
        }
        lb.max(load_bound(&self.ready, self.last_start, need))
    }
}

/// The earliest time by which the workers, free from `ready` (none before `from`), can have
/// spent `need` ms of work between them.
fn load_bound(ready: &[u64], from: u64, need: u64) -> u64 {
    if need == 0 {
        return 0;
    }
    let mut r: Vec<u64> = ready.iter().map(|x| (*x).max(from)).collect();
    r.sort_unstable();
    // With the first k workers busy from r[0..k], M satisfies k*M - sum = need.
    let mut sum = 0u64;
    let mut best = u64::MAX;
    for (k, x) in r.iter().enumerate() {
        sum += x;
        let m = (need + sum).div_ceil(k as u64 + 1);
        if m >= *x {
            best = best.min(m);
        }
    }
    best
}

/// A worker's own order of preference (lower first) of `node` after its previous behavior,
/// or `None` for a worker who is given its steps (see [`greedy_choosing`]).
pub type Preference<'a> = dyn Fn(usize, NodeId, Option<NodeId>) -> Option<f64> + 'a;

/// The list schedule: each step the ready behavior and worker that would finish earliest,
/// where a worker with a preference is only ever given the step it would pick itself.
fn list_schedule(inst: &Instance, prefer: &Preference) -> Partial {
    let mut s = Partial::new(inst);
    while s.left > 0 {
        let options = s.options(inst, false);
        let picks = own_picks(inst, &s, &options, prefer);
        let Some(o) = options
            .into_iter()
            .filter(|(j, w, _, _)| picks.get(w).is_none_or(|p| p == j))
            .min_by_key(|(j, w, start, end)| (*end, *start, *j, *w))
        else {
            break;
        };
        s.place(o);
    }
    s
}

/// The step each worker with a preference takes when it is next free: the first it can start
/// (what is ready when it is free), the one it prefers of those, then the first in the tree.
fn own_picks(
    inst: &Instance,
    s: &Partial,
    options: &[(usize, usize, u64, u64)],
    prefer: &Preference,
) -> BTreeMap<usize, usize> {
    let mut picks: BTreeMap<usize, (u64, f64, usize)> = BTreeMap::new();
    for &(j, w, start, _) in options {
        let after = inst.previous(w, s.last[w], start - s.ready[w]);
        let Some(p) = prefer(w, inst.nodes[j], after) else {
            continue;
        };
        let better = picks.get(&w).is_none_or(|&(s0, p0, j0)| {
            start
                .cmp(&s0)
                .then(p.total_cmp(&p0))
                .then(j.cmp(&j0))
                .is_lt()
        });
        if better {
            picks.insert(w, (start, p, j));
        }
    }
    picks.into_iter().map(|(w, (_, _, j))| (w, j)).collect()
}

struct Search<'i> {
    inst: &'i Instance,
    best: Partial,
    expanded: u64,
    budget: u64,
}

impl Search<'_> {
    fn dfs(&mut self, s: &Partial) {
        if s.left == 0 {
            if s.makespan < self.best.makespan || self.best.left > 0 {
                self.best = s.clone();
            }
            return;
        }
        if self.expanded >= self.budget || s.bound(self.inst) >= self.best.makespan {
            return;
        }
        self.expanded += 1;
        let mut options = s.options(self.inst, true);
        options.sort_by_key(|(j, w, start, end)| (*end, *start, *j, *w));
        for o in options {
            let mut next = s.clone();
            next.place(o);
            self.dfs(&next);
        }
    }
}

fn to_schedule(inst: &Instance, s: &Partial, exact: bool, lower_bound: u64) -> Schedule {
    let mut slots: Vec<Slot> = s
        .slots
        .iter()
        .map(|&(j, w, a, b)| Slot {
            node: inst.nodes[j],
            worker: w,
            start: secs(a),
            end: secs(b),
        })
        .collect();
    slots.sort_by(|a, b| a.start.total_cmp(&b.start).then(a.worker.cmp(&b.worker)));
    Schedule {
        makespan: secs(s.makespan),
        slots,
        exact,
        lower_bound: secs(lower_bound.min(s.makespan)),
    }
}

/// The list schedule of what is left (one selection: the chosen branches, else the least work).
pub fn greedy(p: &Problem) -> Result<Schedule, RuntimeError> {
    greedy_choosing(p, &|_, _, _| None)
}

/// The list schedule of what is left, where the workers with a preference (`prefer` gives
/// `Some`) go about it their own way instead of being given what suits the schedule: when
/// free, each takes what it can start first, the one it prefers of those. That is how a
/// person is modelled (nobody tells them what to do; they take the nearest thing they may),
/// while the others (robots) are given the step that finishes earliest.
pub fn greedy_choosing(p: &Problem, prefer: &Preference) -> Result<Schedule, RuntimeError> {
    let inst = Instance::new(p, least_work(p, p.tree.root())?)?;
    let s = list_schedule(&inst, prefer);
    let lb = Partial::new(&inst).bound(&inst);
    Ok(to_schedule(&inst, &s, s.makespan == lb, lb))
}

/// The shortest schedule of what is left: exact (branch and bound over every selection,
/// assignment and order) for up to [`EXACT_JOBS`] behaviors within [`SEARCH_BUDGET`]; else
/// the best found and a lower bound.
pub fn best(p: &Problem) -> Result<Schedule, RuntimeError> {
    let (sets, all) = match selections(p, p.tree.root(), MAX_SELECTIONS)? {
        Some(v) => (v, true),
        None => (vec![least_work(p, p.tree.root())?], false),
    };
    let mut winner: Option<Schedule> = None;
    let mut lower = u64::MAX;
    let mut exact = all;
    let mut budget = SEARCH_BUDGET;
    for set in sets {
        let inst = Instance::new(p, set)?;
        let root = Partial::new(&inst);
        let lb = root.bound(&inst);
        let greedy = list_schedule(&inst, &|_, _, _| None);
        let mut search = Search {
            inst: &inst,
            best: greedy,
            expanded: 0,
            budget,
        };
        if inst.nodes.len() <= EXACT_JOBS {
            search.dfs(&root);
        }
        budget = budget.saturating_sub(search.expanded);
        let proven = inst.nodes.len() <= EXACT_JOBS && search.expanded < search.budget;
        exact &= proven;
        lower = lower.min(if proven { search.best.makespan } else { lb });
        let found = to_schedule(&inst, &search.best, proven, lb);
        if winner.as_ref().is_none_or(|w| found.makespan < w.makespan) {
            winner = Some(found);
        }
    }
    let mut w = winner.ok_or_else(|| RuntimeError::Config {
        what: "the tree has nothing to schedule".into(),
    })?;
    w.exact = exact;
    w.lower_bound = if exact {
        w.makespan
    } else {
        secs(lower).min(w.makespan)
    };
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use teamtree_tree::parse;

    fn tree(s: &str) -> FlatTree {
        FlatTree::new(&parse(s).expect("tree"))
    }

    fn solve(t: &FlatTree, d: &Durations, workers: usize) -> Schedule {
        best(&Problem {
            tree: t,
            done: &|_| false,
            choice: &|_| None,
            workers: vec![WorkerStart::NOW; workers],
            under_way: vec![],
            durations: d,
        })
        .expect("schedule")
    }

    #[test]
    fn a_then_chain_is_the_sum_of_its_fastest_durations() {
        let t = tree("((PLACE a)THEN(PLACE b)THEN(PLACE c))");
        // Worker 0 takes 2 s, worker 1 takes 5 s: a chain gains nothing from the slow one.
        let d = |w: usize, _: NodeId, _: Option<NodeId>| Some(if w == 0 { 2.0 } else { 5.0 });
        let s = solve(&t, &d, 2);
        assert!(s.exact);
        assert_eq!(s.makespan, 6.0);
        assert!(s.slots.iter().all(|x| x.worker == 0));
    }

    #[test]
    fn and_work_is_balanced_between_a_fast_and_a_slow_worker() {
        let t = tree("((PLACE a)AND(PLACE b)AND(PLACE c)AND(PLACE d))");
        // 4 jobs: fast 1 s each, slow 3 s each: the slow one takes one, the fast three -> 3 s.
        let d = |w: usize, _: NodeId, _: Option<NodeId>| Some(if w == 0 { 1.0 } else { 3.0 });
        let s = solve(&t, &d, 2);
        assert!(s.exact);
        assert_eq!(s.makespan, 3.0);
        assert_eq!(s.slots.iter().filter(|x| x.worker == 1).count(), 1);
        assert_eq!(s.idle(2), vec![0.0, 0.0]);
    }

    #[test]
    fn an_or_takes_the_cheaper_branch_and_nobody_does_the_other() {
        let t = tree("(((PLACE a)THEN(PLACE b))OR(PLACE c))");
        let d = |_: usize, n: NodeId, _: Option<NodeId>| {
            Some(if t.label(n).ends_with('c') { 5.0 } else { 2.0 })
        };
        let s = solve(&t, &d, 1);
        assert_eq!(s.makespan, 4.0);
        assert_eq!(s.slots.len(), 2);
    }

    #[test]
    fn then_order_holds_and_a_worker_does_one_thing_at_a_time() {
        let t = tree("(((PLACE a)AND(PLACE b))THEN((PLACE c)AND(PLACE d)AND(PLACE e)))");
        let d = |w: usize, n: NodeId, _: Option<NodeId>| Some(1.0 + w as f64 + n.0 as f64 * 0.1);
        let s = solve(&t, &d, 3);
        assert!(s.exact);
        let end_of = |o: &str| {
            s.slots
                .iter()
                .find(|x| t.label(x.node).ends_with(o))
                .map(|x| (x.start, x.end))
                .expect("slot")
        };
        let first = end_of("a").1.max(end_of("b").1);
        for o in ["c", "d", "e"] {
            assert!(
                end_of(o).0 >= first,
                "{o} starts before the first THEN step ends"
            );
        }
        for a in &s.slots {
            for b in &s.slots {
                if a != b && a.worker == b.worker {
                    assert!(a.end <= b.start || b.end <= a.start, "{a:?} overlaps {b:?}");
                }
            }
        }
        // Never worse than the list schedule, never below the bound.
        let g = greedy(&Problem {
            tree: &t,
            done: &|_| false,
            choice: &|_| None,
            workers: vec![WorkerStart::NOW; 3],
            under_way: vec![],
            durations: &d,
        })
        .expect("greedy");
        assert!(s.makespan <= g.makespan);
        assert!(s.lower_bound <= s.makespan);
    }

    #[test]
    fn sequence_dependent_durations_are_followed() {
        // Worker 0 takes 1 s for b right after a, 4 s otherwise; a takes 1 s.
        let t = tree("((PLACE a)AND(PLACE b))");
        let a = NodeId(1);
        let d = |_: usize, n: NodeId, after: Option<NodeId>| {
            Some(if n == a || after == Some(a) { 1.0 } else { 4.0 })
        };
        let s = solve(&t, &d, 1);
        assert_eq!(s.makespan, 2.0);
    }

    #[test]
    fn work_under_way_and_done_are_respected() {
        let t = tree("((PLACE a)THEN(PLACE b)THEN(PLACE c))");
        let (a, b) = (NodeId(1), NodeId(2));
        let d = |_: usize, _: NodeId, _: Option<NodeId>| Some(2.0);
        let s = best(&Problem {
            tree: &t,
            done: &|n| n == a,
            choice: &|_| None,
            workers: vec![WorkerStart::NOW; 2],
            under_way: vec![(b, 1, 0.5)],
            durations: &d,
        })
        .expect("schedule");
        // b ends at 0.5 on worker 1, then c takes 2 s on whoever.
        assert_eq!(s.makespan, 2.5);
        assert_eq!(s.slots.len(), 1);
    }

    #[test]
    fn a_worker_with_a_preference_takes_its_own_pick_not_what_suits_the_schedule() {
        // Worker 1 (a person) is quick at b and slower at a; worker 0 (a robot) is a little
        // slower at a and slow at b. Given steps, the person gets b and the robot a (3.5 s).
        // A person who goes for the nearer a first leaves b for after (4 s).
        let t = tree("((PLACE a)AND(PLACE b))");
        let (a, b) = (NodeId(1), NodeId(2));
        let d = |w: usize, n: NodeId, _: Option<NodeId>| {
            Some(match (w, n == a) {
                (0, true) => 3.5,
                (0, false) => 10.0,
                (_, true) => 3.0,
                (_, false) => 1.0,
            })
        };
        let p = Problem {
            tree: &t,
            done: &|_| false,
            choice: &|_| None,
            workers: vec![WorkerStart::NOW; 2],
            under_way: vec![],
            durations: &d,
        };
        let given = greedy(&p).expect("schedule");
        assert_eq!(given.makespan, 3.5);
        let near = |w: usize, n: NodeId, _: Option<NodeId>| {
            (w == 1).then_some(if n == a { 0.1 } else { 0.5 })
        };
        let own = greedy_choosing(&p, &near).expect("schedule");
        assert_eq!(own.makespan, 4.0);
        let person: Vec<NodeId> = own
            .slots
            .iter()
            .filter(|x| x.worker == 1)
            .map(|x| x.node)
            .collect();
        assert_eq!(person, vec![a, b]);
    }

    #[test]
    fn work_under_way_under_an_or_chooses_its_branch() {
        // The cheaper branch is a; b is under way, so the rest of b's branch follows it (what
        // is under way is not a slot).
        let t = tree("((PLACE a)OR((PLACE b)THEN(PLACE c)))");
        let (a, b, c) = (NodeId(1), NodeId(3), NodeId(4));
        let d = |_: usize, n: NodeId, _: Option<NodeId>| Some(if n == a { 1.0 } else { 5.0 });
        let s = greedy(&Problem {
            tree: &t,
            done: &|_| false,
            choice: &|_| None,
            workers: vec![WorkerStart::NOW],
            under_way: vec![(b, 0, 2.0)],
            durations: &d,
        })
        .expect("schedule");
        let nodes: Vec<NodeId> = s.slots.iter().map(|x| x.node).collect();
        assert_eq!(nodes, vec![c]);
        assert_eq!(s.makespan, 7.0);
    }

    #[test]
    fn a_worker_idle_long_enough_starts_from_home() {
        // b takes 1 s right after a, 4 s from home; worker 0 is back home after 2 s idle.
        let t = tree("((PLACE a)THEN(PLACE b))");
        let a = NodeId(1);
        let d = |w: usize, n: NodeId, after: Option<NodeId>| {
            Some(match (w, n == a) {
                (0, true) => 10.0,
                (0, false) => {
                    if after == Some(a) {
                        1.0
                    } else {
                        4.0
                    }
                }
                (_, true) => 3.0,
                (_, false) => 10.0,
            })
        };
        let home = |h: Option<f64>| {
            greedy(&Problem {
                tree: &t,
                done: &|_| false,
                choice: &|_| None,
                workers: vec![
                    WorkerStart {
                        free_at: 0.0,
                        after: Some(a),
                        home_after: h,
                    },
                    WorkerStart::NOW,
                ],
                under_way: vec![],
                durations: &d,
            })
            .expect("schedule")
            .makespan
        };
        // Worker 1 does a (3 s); worker 0, idle meanwhile, does b: from home after 2 s.
        assert_eq!(home(None), 4.0);
        assert_eq!(home(Some(2.0)), 7.0);
    }

    #[test]
    fn two_teammates_on_one_behavior_end_it_when_the_first_does() {
        let t = tree("((PLACE a)THEN(PLACE b))");
        let a = NodeId(1);
        let s = greedy(&Problem {
            tree: &t,
            done: &|_| false,
            choice: &|_| None,
            workers: vec![WorkerStart::NOW; 2],
            under_way: vec![(a, 0, 3.0), (a, 1, 1.0)],
            durations: &|_, _, _| Some(2.0),
        })
        .expect("schedule");
        // a ends at 1 s (worker 1), then b on worker 1 (free at 1 s): 3 s.
        assert_eq!(s.makespan, 3.0);
    }

    #[test]
    fn nobody_able_and_while_are_refused_by_name() {
        let t = tree("((PLACE a)AND(PLACE b))");
        let d = |_: usize, n: NodeId, _: Option<NodeId>| (n.0 != 2).then_some(1.0);
        let e = best(&Problem {
            tree: &t,
            done: &|_| false,
            choice: &|_| None,
            workers: vec![WorkerStart::NOW],
            under_way: vec![],
            durations: &d,
        })
        .expect_err("b cannot be done");
        assert!(e.to_string().contains("PLACE b"), "{e}");
        let w = tree("((HOLD a)WHILE(PLACE b))");
        let e = best(&Problem {
            tree: &w,
            done: &|_| false,
            choice: &|_| None,
            workers: vec![WorkerStart::NOW],
            under_way: vec![],
            durations: &|_, _, _| Some(1.0),
        })
        .expect_err("while");
        assert!(e.to_string().contains("WHILE"), "{e}");
    }

    #[test]
    fn the_search_matches_brute_force_on_small_random_instances() {
        let mut rng = crate::Rng::new(7);
        for _ in 0..40 {
            let n = 2 + rng.below(5);
            let leaves: Vec<String> = (0..n).map(|i| format!("(PLACE o{i})")).collect();
            let op = ["THEN", "AND"][rng.below(2)];
            let inner = ["THEN", "AND"][rng.below(2)];
            let k = 1 + rng.below(n - 1);
            let s = format!(
                "(({}){op}({}))",
                leaves[..k].join(inner),
                leaves[k..].join(inner)
            );
            let t = tree(&s);
            let table: Vec<Vec<f64>> = (0..2)
                .map(|_| (0..t.len()).map(|_| (1 + rng.below(5)) as f64).collect())
                .collect();
            let d = |w: usize, b: NodeId, _: Option<NodeId>| Some(table[w][b.index()]);
            let got = solve(&t, &d, 2);
            assert!(got.exact);
            assert_eq!(got.makespan, brute(&t, &d, 2), "{s} {table:?}");
        }
    }

    /// Every order of the jobs and every assignment, list-scheduled.
    fn brute(t: &FlatTree, d: &Durations, workers: usize) -> f64 {
        let p = Problem {
            tree: t,
            done: &|_| false,
            choice: &|_| None,
            workers: vec![WorkerStart::NOW; workers],
            under_way: vec![],
            durations: d,
        };
        let inst = Instance::new(&p, t.behaviors.clone()).expect("instance");
        let n = inst.nodes.len();
        let mut best = u64::MAX;
        let mut order: Vec<usize> = (0..n).collect();
        permute(&mut order, 0, &mut |o| {
            for code in 0..workers.pow(n as u32) {
                let mut s = Partial::new(&inst);
                let mut c = code;
                let mut ok = true;
                for &j in o {
                    let w = c % workers;
                    c /= workers;
                    let Some(r) = s.ready_at(&inst, j) else {
                        ok = false;
                        break;
                    };
                    let start = r.max(s.ready[w]);
                    let Some(dd) = inst.duration(w, j, s.last[w], start - s.ready[w]) else {
                        ok = false;
                        break;
                    };
                    s.place((j, w, start, start + dd));
                }
                if ok {
                    best = best.min(s.makespan);
                }
            }
        });
        secs(best)
    }

    fn permute(v: &mut Vec<usize>, k: usize, f: &mut dyn FnMut(&[usize])) {
        if k == v.len() {
            f(v);
            return;
        }
        for i in k..v.len() {
            v.swap(k, i);
            permute(v, k + 1, f);
            v.swap(k, i);
        }
    }
}
