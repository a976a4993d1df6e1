//! The default learner: infer the constraints from the demonstrations directly, preferring the
//! most specific tree (the fewest complete sequences) that accepts every good and no bad
//! demonstration.
//!
//! Top-down, on a set of objects S and the good demonstrations restricted to S:
//! 1. **OR** — if the objects fall into groups that never occur together in one demonstration,
//!    S is an OR of the groups (each demonstration goes to the group it uses).
//! 2. **THEN** — the smallest *cut*: a set P such that in every demonstration the objects of P
//!    come first and both P and the rest occur. The smallest cut containing a set is unique
//!    (cuts are closed under intersection) and is found by closure: add every demonstration's
//!    first object, then everything up to the last object already in P. Cuts repeat on the rest,
//!    giving S = B1 THEN B2 THEN ... (the finest order the demonstrations allow).
//! 3. **AND** — otherwise S is an AND of blocks that every demonstration uses. Start from the
//!    finest ones (objects that never occur together are alternatives and share a block), then
//!    repeatedly merge the two blocks whose own tree narrows the language most against the AND
//!    of the two, while some merge narrows it.
//!
//! A step whose parts have no tree is skipped (larger THEN cuts are tried before AND). Results
//! are memoised per object set: the demonstrations a set sees are the good ones restricted to
//! it, so the set alone decides the answer.
//!
//! Each step keeps every good demonstration accepted and picks the narrowest constraint the
//! demonstrations allow. When the result still misses a good or accepts a bad demonstration, a
//! local search (change a constraint, swap two objects, swap the
//! children of a node) then lowers, in this order, the good demonstrations rejected, the bad
//! demonstrations accepted, and the number of complete sequences.

use std::collections::HashMap;

use teamtree_tree::Goal;

use crate::demos::Demos;
use crate::language::Expr;

/// Union-find over object ids.
struct Sets {
    parent: Vec<usize>,
}

impl Sets {
    fn new(n: usize) -> Sets {
        Sets {
            parent: (0..n).collect(),
        }
    }

    fn find(&mut self, x: usize) -> usize {
        let mut r = x;
        while self.parent[r] != r {
            r = self.parent[r];
        }
        let mut x = x;
        while self.parent[x] != r {
            let next = self.parent[x];
            self.parent[x] = r;
            x = next;
        }
        r
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.parent[ra.max(rb)] = ra.min(rb);
        }
    }
}

fn bits(mask: u64) -> impl Iterator<Item = u8> {
    (0..64u8).filter(move |b| mask & (1 << b) != 0)
}

fn restrict(demos: &[Vec<u8>], mask: u64) -> Vec<Vec<u8>> {
    demos
        .iter()
        .map(|d| {
            d.iter()
                .copied()
                .filter(|o| mask & (1 << o) != 0)
                .collect::<Vec<u8>>()
        })
        .filter(|d| !d.is_empty())
        .collect()
}

fn mask_of(d: &[u8]) -> u64 {
    d.iter().fold(0, |m, &o| m | (1 << o))
}

/// Group the objects of `s` by a union-find, as masks ordered by their first object's first
/// appearance in `demos`.
fn groups(s: u64, sets: &mut Sets, demos: &[Vec<u8>]) -> Vec<u64> {
    let mut order: Vec<u8> = Vec::new();
    for d in demos {
        for &o in d {
            if !order.contains(&o) {
                order.push(o);
            }
        }
    }
    for o in bits(s) {
        if !order.contains(&o) {
            order.push(o);
        }
    }
    let mut out: Vec<(usize, u64)> = Vec::new();
    for o in order {
        let r = sets.find(o as usize);
        match out.iter_mut().find(|(root, _)| *root == r) {
            Some((_, m)) => *m |= 1 << o,
            None => out.push((r, 1 << o)),
        }
    }
    out.into_iter().map(|(_, m)| m).collect()
}

/// The smallest cut of `s` containing `seed` (see the module comment), or `None` if there is
/// none short of `s`.
fn smallest_cut(s: u64, demos: &[Vec<u8>], seed: u64) -> Option<u64> {
    let mut p: u64 = demos
        .iter()
        .filter_map(|d| d.first())
        .fold(seed, |m, &o| m | (1 << o));
    loop {
        let before = p;
        for d in demos {
            if let Some(last) = d.iter().rposition(|o| p & (1 << o) != 0) {
                p |= mask_of(&d[..=last]);
            } else if let Some(&first) = d.first() {
                p |= 1 << first;
            }
        }
        if p == before {
            break;
        }
    }
    let proper = p & s != s && demos.iter().all(|d| mask_of(d) & !p != 0);
    proper.then_some(p & s)
}

/// The finest AND blocks of `s`: objects that never occur together share a block, and blocks
/// some demonstration lacks are put together; `None` unless two or more blocks result.
fn and_blocks(s: u64, demos: &[Vec<u8>]) -> Option<Vec<u64>> {
    let mut sets = Sets::new(64);
    // Objects that never occur together are alternatives (under one OR): same block.
    let objs: Vec<u8> = bits(s).collect();
    let masks: Vec<u64> = demos.iter().map(|d| mask_of(d)).collect();
    for (i, &a) in objs.iter().enumerate() {
        for &b in &objs[i + 1..] {
            let pair = (1u64 << a) | (1u64 << b);
            if !masks.iter().any(|m| m & pair == pair) {
                sets.union(a as usize, b as usize);
            }
        }
    }
    let blocks = groups(s, &mut sets, demos);
    // Every block must occur in every demonstration; put the ones that do not together.
    let used_by_all = |b: u64| demos.iter().all(|d| mask_of(d) & b != 0);
    let (full, partial): (Vec<u64>, Vec<u64>) = blocks.into_iter().partition(|b| used_by_all(*b));
    let mut blocks = full;
    if !partial.is_empty() {
        let rest = partial.iter().fold(0, |m, b| m | b);
        if !used_by_all(rest) {
            return None;
        }
        blocks.push(rest);
    }
    (blocks.len() >= 2).then_some(blocks)
}

/// Builds the most specific tree for each object set (memoised: the demonstrations a set sees
/// are the good ones restricted to it, so the set alone decides the answer).
struct Builder<'a> {
    demos: &'a [Vec<u8>],
    memo: HashMap<u64, Option<Expr>>,
}

impl Builder<'_> {
    /// A tree over `s` that accepts every good demonstration restricted to `s`, or `None`.
    fn build(&mut self, s: u64) -> Option<Expr> {
        if let Some(e) = self.memo.get(&s) {
            return e.clone();
        }
        let e = self.build_new(s);
        self.memo.insert(s, e.clone());
        e
    }

    /// A tree of `goal` over `blocks`, if every block has one.
    fn compose(&mut self, goal: Goal, blocks: &[u64]) -> Option<Expr> {
        let children = blocks
            .iter()
            .map(|&b| self.build(b))
            .collect::<Option<Vec<Expr>>>()?;
        Some(Expr::chain(goal, children))
    }

    /// AND blocks of `s`: start from the finest blocks every demonstration uses (objects that
    /// never occur together share a block), then merge the pair of blocks whose joint tree
    /// narrows the language most against the AND of the two, while some merge narrows it.
    fn and_split(&mut self, s: u64, demos: &[Vec<u8>]) -> Option<Vec<u64>> {
        let mut blocks = and_blocks(s, demos)?;
        loop {
            let mut best: Option<(f64, usize, usize)> = None;
            for i in 0..blocks.len() {
                for j in i + 1..blocks.len() {
                    let union = blocks[i] | blocks[j];
                    if union == s {
                        continue;
                    }
                    let (Some(a), Some(b), Some(m)) = (
                        self.build(blocks[i]),
                        self.build(blocks[j]),
                        self.build(union),
                    ) else {
                        continue;
                    };
                    let apart = Expr::op(Goal::And, a, b).count() as f64;
                    let joint = m.count() as f64;
                    if joint < apart && best.is_none_or(|(r, _, _)| apart / joint > r) {
                        best = Some((apart / joint, i, j));
                    }
                }
            }
            match best {
                Some((_, i, j)) => {
                    blocks[i] |= blocks[j];
                    blocks.remove(j);
                }
                None => return Some(blocks),
            }
        }
    }

    fn build_new(&mut self, s: u64) -> Option<Expr> {
        if s.count_ones() == 1 {
            return Some(Expr::Leaf(s.trailing_zeros() as u8));
        }
        let demos = restrict(self.demos, s);
        // Every object of `s` occurs in some demonstration here (the top set is their union,
        // and every split below keeps that), so `demos` is not empty.
        // 1. OR: groups of objects that never occur together.
        let mut sets = Sets::new(64);
        for d in &demos {
            for w in d.windows(2) {
                sets.union(w[0] as usize, w[1] as usize);
            }
        }
        let alts = groups(s, &mut sets, &demos);
        if alts.len() >= 2 {
            if let Some(e) = self.compose(Goal::Or, &alts) {
                return Some(e);
            }
        }
        // 2. THEN: the smallest cut whose two sides both have trees; larger cuts if needed.
        if let Some(p0) = smallest_cut(s, &demos, 0) {
            let mut cuts = vec![p0];
            for o in bits(s & !p0) {
                if let Some(p) = smallest_cut(s, &demos, p0 | (1 << o)) {
                    if !cuts.contains(&p) {
                        cuts.push(p);
                    }
                }
            }
            cuts.sort_by_key(|p| p.count_ones());
            for p in cuts {
                if let Some(e) = self.compose(Goal::Then, &[p, s & !p]) {
                    return Some(e);
                }
            }
        }
        // 3. AND.
        if let Some(blocks) = self.and_split(s, &demos) {
            if let Some(e) = self.compose(Goal::And, &blocks) {
                return Some(e);
            }
        }
        None
    }
}

/// The most specific tree the good demonstrations allow (before the local search); `None`
/// when no THEN/AND/OR tree accepts all of them.
pub fn construct(demos: &Demos) -> Option<Expr> {
    let all = demos.good.iter().fold(0u64, |m, d| m | mask_of(d));
    Builder {
        demos: &demos.good,
        memo: HashMap::new(),
    }
    .build(all)
}

/// Lexicographic cost: good rejected, bad accepted, language size.
fn cost(tree: &Expr, demos: &Demos) -> (usize, usize, u128) {
    let (good, bad) = demos.score(tree);
    (demos.good.len() - good, bad, tree.count())
}

fn internal_nodes(e: &Expr, path: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
    if let Expr::Op(_, cs) = e {
        out.push(path.clone());
        for (i, c) in cs.iter().enumerate() {
            path.push(i);
            internal_nodes(c, path, out);
            path.pop();
        }
    }
}

fn at_mut<'a>(e: &'a mut Expr, path: &[usize]) -> Option<&'a mut Expr> {
    match path.split_first() {
        None => Some(e),
        Some((&i, rest)) => match e {
            Expr::Op(_, cs) => cs.get_mut(i).and_then(|c| at_mut(c, rest)),
            Expr::Leaf(_) => None,
        },
    }
}

fn neighbours(tree: &Expr) -> Vec<Expr> {
    let mut out = Vec::new();
    let mut nodes = Vec::new();
    internal_nodes(tree, &mut Vec::new(), &mut nodes);
    for path in &nodes {
        for g in [Goal::Then, Goal::And, Goal::Or] {
            let mut t = tree.clone();
            if let Some(Expr::Op(goal, _)) = at_mut(&mut t, path) {
                if *goal != g {
                    *goal = g;
                    out.push(t);
                }
            }
        }
        let mut t = tree.clone();
        if let Some(Expr::Op(Goal::Then, cs)) = at_mut(&mut t, path) {
            cs.reverse();
            out.push(t);
        }
    }
    let leaves: Vec<u8> = {
        let mut v = Vec::new();
        tree.visit_leaves(&mut |o| v.push(o));
        v
    };
    for i in 0..leaves.len() {
        for j in i + 1..leaves.len() {
            let (a, b) = (leaves[i], leaves[j]);
            out.push(swap_leaves(tree, a, b));
        }
    }
    out
}

fn swap_leaves(e: &Expr, a: u8, b: u8) -> Expr {
    match e {
        Expr::Leaf(o) if *o == a => Expr::Leaf(b),
        Expr::Leaf(o) if *o == b => Expr::Leaf(a),
        Expr::Leaf(o) => Expr::Leaf(*o),
        Expr::Op(g, cs) => Expr::Op(*g, cs.iter().map(|c| swap_leaves(c, a, b)).collect()),
    }
}

/// Steepest descent on [`cost`] from `start`, at most `max_steps` improving moves.
pub fn refine(start: Expr, demos: &Demos, max_steps: usize) -> Expr {
    let mut best = start.binarized();
    let mut best_cost = cost(&best, demos);
    for _ in 0..max_steps {
        let mut improved = None;
        for n in neighbours(&best) {
            let c = cost(&n, demos);
            if c < improved.as_ref().map(|(cc, _)| *cc).unwrap_or(best_cost) {
                improved = Some((c, n));
            }
        }
        match improved {
            Some((c, n)) => {
                best = n;
                best_cost = c;
            }
            None => break,
        }
    }
    best
}

/// Construct; refine by local search when the result misses a good demonstration or accepts a
/// bad one (or when no tree accepts all the good ones: then start from an AND of everything).
pub fn infer(demos: &Demos) -> Expr {
    let all = demos.good.iter().fold(0u64, |m, d| m | mask_of(d));
    // Flatten, sort AND/OR children, and nest to the left as the seed prints its trees.
    let start = construct(demos)
        .map(|e| e.canonical().binarized())
        .unwrap_or_else(|| Expr::chain(Goal::And, bits(all).map(Expr::Leaf).collect()));
    let (good, bad) = demos.score(&start);
    if good == demos.good.len() && bad == 0 {
        return start;
    }
    refine(start, demos, 4 * demos.objects() + 8)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demos(good: &[&[&str]], bad: &[&[&str]]) -> Demos {
        let g: Vec<Vec<&str>> = good.iter().map(|d| d.to_vec()).collect();
        let b: Vec<Vec<&str>> = bad.iter().map(|d| d.to_vec()).collect();
        match Demos::from_names(&g, &b, "test") {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        }
    }

    fn learned(d: &Demos) -> String {
        infer(d).to_node(&d.alphabet).to_string()
    }

    #[test]
    fn one_order_is_a_then_chain() {
        let d = demos(&[&["a", "b", "c"]], &[]);
        assert_eq!(learned(&d), "(((PLACE a)THEN(PLACE b))THEN(PLACE c))");
    }

    #[test]
    fn both_orders_make_an_and_and_never_together_an_or() {
        let d = demos(&[&["a", "b", "x"], &["b", "a", "y"]], &[]);
        assert_eq!(
            learned(&d),
            "(((PLACE a)AND(PLACE b))THEN((PLACE x)OR(PLACE y)))"
        );
    }

    #[test]
    fn interleaved_chains_are_an_and_of_thens() {
        let d = demos(
            &[
                &["a", "c", "b", "d"],
                &["c", "d", "a", "b"],
                &["a", "b", "c", "d"],
                &["c", "a", "d", "b"],
            ],
            &[],
        );
        let t = infer(&d);
        assert_eq!(t.count(), 6);
        assert!(d.good.iter().all(|g| t.accepts(g)));
    }

    #[test]
    fn every_good_accepted_and_no_bad_on_fig_6_2() {
        let d = demos(
            &[
                &[
                    "blue_leg",
                    "green_leg",
                    "yellow_bar",
                    "pink_bar",
                    "orange_top",
                ],
                &[
                    "blue_leg",
                    "green_leg",
                    "pink_bar",
                    "yellow_bar",
                    "purple_top",
                ],
                &[
                    "green_leg",
                    "blue_leg",
                    "pink_bar",
                    "yellow_bar",
                    "orange_top",
                ],
            ],
            &[
                &[
                    "pink_bar",
                    "purple_top",
                    "yellow_bar",
                    "blue_leg",
                    "green_leg",
                ],
                &[
                    "yellow_bar",
                    "pink_bar",
                    "orange_top",
                    "blue_leg",
                    "green_leg",
                ],
            ],
        );
        let t = infer(&d);
        assert_eq!(d.score(&t), (3, 0));
        assert_eq!(t.count(), 8);
    }

    #[test]
    fn bad_demonstrations_steer_the_local_search() {
        // Good ones alone allow `a` anywhere relative to b/c; a bad one forbids `a` last.
        let d = demos(&[&["a", "b", "c"], &["b", "a", "c"]], &[&["b", "c", "a"]]);
        let t = infer(&d);
        assert_eq!(d.score(&t), (2, 0));
    }
}
