//! The language of a THEN/AND/OR tree: the set of complete sequences (orders in which the objects
//! are placed) it accepts.
//!
//! Semantics, for a tree in which every object appears once:
//! - a leaf `(PLACE x)` accepts exactly `[x]`;
//! - THEN: the concatenation — every object of the left child before every object of the right;
//! - AND: the shuffle — both children complete, their sequences interleaved in any way (a team
//!   works AND children concurrently, so one child need not finish before the other starts);
//! - OR: exactly one child, and no object of the others.
//!
//! Because objects are distinct, membership decomposes over the restriction of the sequence to
//! each subtree's objects, and is decided in one pass from the positions of the objects
//! ([`Expr::accepts`]). A *partial* sequence (a bad demonstration the teacher broke off) is
//! accepted when it is a prefix of some complete sequence ([`Expr::accepts_prefix`]).

use std::collections::HashMap;

use teamtree_tree::{Goal, Node, NodeKind};

use crate::LearnError;
use crate::Rng;

/// The most objects a learner or a language check handles (object sets are `u64` masks).
pub const MAX_OBJECTS: usize = 64;

/// Enumerate a language exactly when it has at most this many sequences; sample above it.
pub const ENUMERATE_LIMIT: u128 = 200_000;

/// Sequences sampled each way by [`same_language`] when a language is too large to enumerate.
pub const SAMPLES: usize = 4_000;

const ABSENT: u32 = u32::MAX;

/// Object names numbered `0..n` (the seed numbers them `1..n`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Alphabet {
    names: Vec<String>,
    index: HashMap<String, u8>,
}

impl Alphabet {
    pub fn new() -> Alphabet {
        Alphabet::default()
    }

    /// The id of `name` (lower-cased, as the tree crate stores objects), adding it if new.
    pub fn intern(&mut self, name: &str) -> Result<u8, LearnError> {
        let key = name.to_ascii_lowercase();
        if let Some(&id) = self.index.get(&key) {
            return Ok(id);
        }
        if self.names.len() >= MAX_OBJECTS {
            return Err(LearnError::TooManyObjects {
                count: self.names.len() + 1,
                max: MAX_OBJECTS,
            });
        }
        let id = self.names.len() as u8;
        self.index.insert(key.clone(), id);
        self.names.push(key);
        Ok(id)
    }

    pub fn id(&self, name: &str) -> Option<u8> {
        self.index.get(&name.to_ascii_lowercase()).copied()
    }

    pub fn name(&self, id: u8) -> &str {
        &self.names[id as usize]
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    pub fn len(&self) -> usize {
        self.names.len()
    }

    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Map names to ids; `None` when a name is not in the alphabet.
    pub fn ids<S: AsRef<str>>(&self, seq: &[S]) -> Option<Vec<u8>> {
        seq.iter().map(|s| self.id(s.as_ref())).collect()
    }
}

/// A THEN/AND/OR tree over object ids: the learner's working form of a [`Node`].
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Expr {
    Leaf(u8),
    /// `Goal` is THEN, AND or OR; two or more children.
    Op(Goal, Vec<Expr>),
}

/// What one subtree makes of one sequence (given as object positions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Eval {
    /// Some object of the subtree occurs.
    pub present: bool,
    /// First and last position of the subtree's objects (meaningful when `present`).
    pub min: u32,
    pub max: u32,
    /// The restriction of the sequence to the subtree's objects is a complete sequence of it.
    pub complete: bool,
    /// ... is a prefix of a complete sequence (the empty restriction is a prefix).
    pub prefix: bool,
}

impl Eval {
    pub fn leaf(pos: u32) -> Eval {
        let present = pos != ABSENT;
        Eval {
            present,
            min: pos,
            max: pos,
            complete: present,
            prefix: true,
        }
    }

    /// Combine the evaluations of two children under `goal` (THEN, AND or OR).
    pub fn combine(goal: Goal, l: Eval, r: Eval) -> Eval {
        let present = l.present || r.present;
        let (min, max) = match (l.present, r.present) {
            (true, true) => (l.min.min(r.min), l.max.max(r.max)),
            (true, false) => (l.min, l.max),
            (false, true) => (r.min, r.max),
            (false, false) => (ABSENT, ABSENT),
        };
        let (complete, prefix) = match goal {
            Goal::Then => {
                let ordered = l.max < r.min;
                let complete = l.complete && r.complete && ordered;
                let prefix = if r.present {
                    l.complete && ordered && r.prefix
                } else {
                    l.prefix
                };
                (complete, prefix)
            }
            Goal::Or => {
                let complete = (l.complete && !r.present) || (r.complete && !l.present);
                let prefix = !(l.present && r.present) && l.prefix && r.prefix;
                (complete, prefix)
            }
            // AND (WHILE and SKILL never reach here: `Expr::from_node` rejects them).
            _ => (l.complete && r.complete, l.prefix && r.prefix),
        };
        Eval {
            present,
            min,
            max,
            complete,
            prefix,
        }
    }
}

/// Positions of the objects of `seq` (indexed by id), or `None` if an object repeats.
pub fn positions(seq: &[u8]) -> Option<[u32; MAX_OBJECTS]> {
    let mut pos = [ABSENT; MAX_OBJECTS];
    for (i, &o) in seq.iter().enumerate() {
        let slot = pos.get_mut(o as usize)?;
        if *slot != ABSENT {
            return None;
        }
        *slot = i as u32;
    }
    Some(pos)
}

/// Bit mask of the objects in `seq`.
pub fn seq_mask(seq: &[u8]) -> u64 {
    seq.iter().fold(0, |m, &o| m | (1u64 << o))
}

fn binomials() -> &'static [Vec<u128>] {
    static TABLE: std::sync::OnceLock<Vec<Vec<u128>>> = std::sync::OnceLock::new();
    TABLE.get_or_init(binomial_table)
}

fn binomial_table() -> Vec<Vec<u128>> {
    let mut c = vec![vec![0u128; MAX_OBJECTS + 1]; MAX_OBJECTS + 1];
    for n in 0..=MAX_OBJECTS {
        c[n][0] = 1;
        for k in 1..=n {
            c[n][k] = c[n - 1][k - 1].saturating_add(c[n - 1][k]);
        }
    }
    c
}

impl Expr {
    /// Read a tree; objects get ids in `alphabet` (added if new). Only THEN, AND and OR goals
    /// have a sequence language; every object must appear once.
    pub fn from_node(node: &Node, alphabet: &mut Alphabet) -> Result<Expr, LearnError> {
        let e = Expr::from_node_inner(node, alphabet)?;
        let mut seen = 0u64;
        let mut dup = None;
        e.visit_leaves(&mut |o| {
            if seen & (1 << o) != 0 && dup.is_none() {
                dup = Some(o);
            }
            seen |= 1 << o;
        });
        match dup {
            Some(o) => Err(LearnError::TreeRepeatsObject {
                object: alphabet.name(o).to_string(),
            }),
            None => Ok(e),
        }
    }

    fn from_node_inner(node: &Node, alphabet: &mut Alphabet) -> Result<Expr, LearnError> {
        match &node.kind {
            NodeKind::Behavior(b) => Ok(Expr::Leaf(alphabet.intern(&b.object)?)),
            NodeKind::Goal { goal, children } => {
                if !matches!(goal, Goal::Then | Goal::And | Goal::Or) {
                    return Err(LearnError::UnsupportedGoal {
                        goal: goal.to_string(),
                    });
                }
                let cs = children
                    .iter()
                    .map(|c| Expr::from_node_inner(c, alphabet))
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(match cs.len() {
                    1 => cs.into_iter().next().unwrap_or(Expr::Leaf(0)),
                    _ => Expr::Op(*goal, cs),
                })
            }
        }
    }

    /// The tree, every leaf a `PLACE`.
    pub fn to_node(&self, alphabet: &Alphabet) -> Node {
        match self {
            Expr::Leaf(o) => Node::place(alphabet.name(*o)),
            Expr::Op(g, cs) => Node::goal(*g, cs.iter().map(|c| c.to_node(alphabet)).collect()),
        }
    }

    /// A binary node.
    pub fn op(goal: Goal, l: Expr, r: Expr) -> Expr {
        Expr::Op(goal, vec![l, r])
    }

    /// Build a left-nested binary chain `((a g b) g c) ...` (or the item itself if alone).
    pub fn chain(goal: Goal, items: Vec<Expr>) -> Expr {
        let mut it = items.into_iter();
        let first = it.next().unwrap_or(Expr::Leaf(0));
        it.fold(first, |acc, e| Expr::op(goal, acc, e))
    }

    pub fn visit_leaves(&self, f: &mut impl FnMut(u8)) {
        match self {
            Expr::Leaf(o) => f(*o),
            Expr::Op(_, cs) => cs.iter().for_each(|c| c.visit_leaves(f)),
        }
    }

    pub fn mask(&self) -> u64 {
        let mut m = 0u64;
        self.visit_leaves(&mut |o| m |= 1 << o);
        m
    }

    pub fn leaves(&self) -> usize {
        self.mask().count_ones() as usize
    }

    /// Evaluate against object positions (see [`positions`]).
    pub fn eval(&self, pos: &[u32; MAX_OBJECTS]) -> Eval {
        match self {
            Expr::Leaf(o) => Eval::leaf(pos[*o as usize]),
            Expr::Op(g, cs) => {
                let mut it = cs.iter();
                let first = it.next().map(|c| c.eval(pos)).unwrap_or(Eval::leaf(ABSENT));
                it.fold(first, |acc, c| Eval::combine(*g, acc, c.eval(pos)))
            }
        }
    }

    /// `seq` is a complete sequence of the tree.
    pub fn accepts(&self, seq: &[u8]) -> bool {
        let Some(pos) = positions(seq) else {
            return false;
        };
        seq_mask(seq) & !self.mask() == 0 && self.eval(&pos).complete
    }

    /// `seq` is a prefix of a complete sequence of the tree (a complete one included).
    pub fn accepts_prefix(&self, seq: &[u8]) -> bool {
        let Some(pos) = positions(seq) else {
            return false;
        };
        seq_mask(seq) & !self.mask() == 0 && self.eval(&pos).prefix
    }

    /// Number of complete sequences of each length (index = length), saturating at `u128::MAX`.
    pub fn count_by_length(&self) -> Vec<u128> {
        self.counts(binomials())
    }

    fn counts(&self, binom: &[Vec<u128>]) -> Vec<u128> {
        match self {
            Expr::Leaf(_) => vec![0, 1],
            Expr::Op(g, cs) => {
                let mut it = cs.iter();
                let mut acc = it.next().map(|c| c.counts(binom)).unwrap_or_default();
                for c in it {
                    let b = c.counts(binom);
                    let mut out = vec![0u128; acc.len().max(b.len()) + acc.len() + b.len()];
                    match g {
                        Goal::Or => {
                            for (i, v) in acc.iter().chain(b.iter()).enumerate() {
                                let at = if i < acc.len() { i } else { i - acc.len() };
                                out[at] = out[at].saturating_add(*v);
                            }
                        }
                        _ => {
                            for (i, x) in acc.iter().enumerate() {
                                for (j, y) in b.iter().enumerate() {
                                    if *x == 0 || *y == 0 {
                                        continue;
                                    }
                                    let mut v = x.saturating_mul(*y);
                                    if *g != Goal::Then {
                                        v = v.saturating_mul(binom[i + j][i]);
                                    }
                                    out[i + j] = out[i + j].saturating_add(v);
                                }
                            }
                        }
                    }
                    while out.last() == Some(&0) {
                        out.pop();
                    }
                    acc = out;
                }
                acc
            }
        }
    }

    /// Number of complete sequences (saturating at `u128::MAX`).
    pub fn count(&self) -> u128 {
        self.count_by_length()
            .iter()
            .fold(0u128, |a, b| a.saturating_add(*b))
    }

    /// Every complete sequence, or `None` if there are more than `limit`.
    pub fn enumerate(&self, limit: u128) -> Option<Vec<Vec<u8>>> {
        if self.count() > limit {
            return None;
        }
        Some(self.words())
    }

    fn words(&self) -> Vec<Vec<u8>> {
        match self {
            Expr::Leaf(o) => vec![vec![*o]],
            Expr::Op(g, cs) => {
                let mut it = cs.iter();
                let mut acc = it.next().map(|c| c.words()).unwrap_or_default();
                for c in it {
                    let b = c.words();
                    let mut out = Vec::new();
                    match g {
                        Goal::Or => {
                            out = acc;
                            out.extend(b);
                        }
                        Goal::Then => {
                            for u in &acc {
                                for v in &b {
                                    out.push(u.iter().chain(v).copied().collect());
                                }
                            }
                        }
                        _ => {
                            for u in &acc {
                                for v in &b {
                                    interleavings(u, v, &mut Vec::new(), &mut out);
                                }
                            }
                        }
                    }
                    acc = out;
                }
                acc
            }
        }
    }

    /// Flatten nested same-goal nodes and sort the children of AND and OR: two trees with the
    /// same canonical form have the same language.
    pub fn canonical(&self) -> Expr {
        match self {
            Expr::Leaf(o) => Expr::Leaf(*o),
            Expr::Op(g, cs) => {
                let mut flat = Vec::new();
                for c in cs {
                    match c.canonical() {
                        Expr::Op(cg, ccs) if cg == *g => flat.extend(ccs),
                        other => flat.push(other),
                    }
                }
                if *g != Goal::Then {
                    flat.sort();
                }
                Expr::Op(*g, flat)
            }
        }
    }

    /// The same tree as binary nodes, n-ary nodes nested to the left.
    pub fn binarized(&self) -> Expr {
        match self {
            Expr::Leaf(o) => Expr::Leaf(*o),
            Expr::Op(g, cs) => Expr::chain(*g, cs.iter().map(Expr::binarized).collect()),
        }
    }
}

fn interleavings(u: &[u8], v: &[u8], cur: &mut Vec<u8>, out: &mut Vec<Vec<u8>>) {
    if u.is_empty() || v.is_empty() {
        let mut w = cur.clone();
        w.extend_from_slice(u);
        w.extend_from_slice(v);
        out.push(w);
        return;
    }
    cur.push(u[0]);
    interleavings(&u[1..], v, cur, out);
    cur.pop();
    cur.push(v[0]);
    interleavings(u, &v[1..], cur, out);
    cur.pop();
}

/// A binary tree with the number of sequences of each length at every node (as `f64`), for
/// drawing sequences uniformly at random.
struct Counted {
    counts: Vec<f64>,
    node: CountedNode,
}

enum CountedNode {
    Leaf(u8),
    Op(Goal, Box<Counted>, Box<Counted>),
}

impl Counted {
    fn new(e: &Expr) -> Counted {
        match e.binarized() {
            Expr::Leaf(o) => Counted {
                counts: vec![0.0, 1.0],
                node: CountedNode::Leaf(o),
            },
            Expr::Op(g, cs) => {
                let mut it = cs.into_iter();
                let (l, r) = match (it.next(), it.next()) {
                    (Some(l), Some(r)) => (Counted::new(&l), Counted::new(&r)),
                    (Some(l), None) => return Counted::new(&l),
                    _ => {
                        return Counted {
                            counts: vec![0.0],
                            node: CountedNode::Leaf(0),
                        }
                    }
                };
                let mut counts = vec![0.0; l.counts.len() + r.counts.len()];
                for (i, x) in l.counts.iter().enumerate() {
                    for (j, y) in r.counts.iter().enumerate() {
                        match g {
                            Goal::Or => {}
                            Goal::Then => counts[i + j] += x * y,
                            _ => counts[i + j] += x * y * binom_f64(i + j, i),
                        }
                    }
                }
                if g == Goal::Or {
                    for (i, x) in l.counts.iter().enumerate() {
                        counts[i] += x;
                    }
                    for (i, y) in r.counts.iter().enumerate() {
                        counts[i] += y;
                    }
                }
                Counted {
                    counts,
                    node: CountedNode::Op(g, Box::new(l), Box::new(r)),
                }
            }
        }
    }

    fn at(&self, len: usize) -> f64 {
        self.counts.get(len).copied().unwrap_or(0.0)
    }

    /// A uniformly drawn complete sequence of length `len` (which must have a positive count).
    fn sample_len(&self, len: usize, rng: &mut Rng, out: &mut Vec<u8>) {
        match &self.node {
            CountedNode::Leaf(o) => out.push(*o),
            CountedNode::Op(Goal::Or, l, r) => {
                if rng.weighted(&[l.at(len), r.at(len)]) == 0 {
                    l.sample_len(len, rng, out)
                } else {
                    r.sample_len(len, rng, out)
                }
            }
            CountedNode::Op(g, l, r) => {
                let then = *g == Goal::Then;
                let w: Vec<f64> = (0..=len)
                    .map(|k| {
                        let base = l.at(k) * r.at(len - k);
                        if then {
                            base
                        } else {
                            base * binom_f64(len, k)
                        }
                    })
                    .collect();
                let k = rng.weighted(&w);
                let (mut u, mut v) = (Vec::new(), Vec::new());
                l.sample_len(k, rng, &mut u);
                r.sample_len(len - k, rng, &mut v);
                if then {
                    out.extend(u);
                    out.extend(v);
                } else {
                    // A uniformly random interleaving.
                    let (mut i, mut j) = (0, 0);
                    while i < u.len() || j < v.len() {
                        let left = u.len() - i;
                        let total = left + v.len() - j;
                        if rng.below(total) < left {
                            out.push(u[i]);
                            i += 1;
                        } else {
                            out.push(v[j]);
                            j += 1;
                        }
                    }
                }
            }
        }
    }

    fn sample(&self, rng: &mut Rng) -> Vec<u8> {
        let len = rng.weighted(&self.counts);
        let mut out = Vec::with_capacity(len);
        self.sample_len(len, rng, &mut out);
        out
    }
}

fn binom_f64(n: usize, k: usize) -> f64 {
    let k = k.min(n.saturating_sub(k));
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

impl Expr {
    /// `n` complete sequences drawn uniformly at random from the language.
    pub fn sample(&self, n: usize, rng: &mut Rng) -> Vec<Vec<u8>> {
        let c = Counted::new(self);
        (0..n).map(|_| c.sample(rng)).collect()
    }
}

fn expr_of(tree: &Node) -> Result<(Expr, Alphabet), LearnError> {
    let mut a = Alphabet::new();
    let e = Expr::from_node(tree, &mut a)?;
    Ok((e, a))
}

/// `seq` (object names) is a complete sequence of `tree`.
pub fn accepts<S: AsRef<str>>(tree: &Node, seq: &[S]) -> Result<bool, LearnError> {
    let (e, a) = expr_of(tree)?;
    Ok(a.ids(seq).is_some_and(|ids| e.accepts(&ids)))
}

/// `seq` is a prefix of some complete sequence of `tree` (how a partial bad demonstration fits).
pub fn accepts_prefix<S: AsRef<str>>(tree: &Node, seq: &[S]) -> Result<bool, LearnError> {
    let (e, a) = expr_of(tree)?;
    Ok(a.ids(seq).is_some_and(|ids| e.accepts_prefix(&ids)))
}

/// How many complete sequences `tree` accepts (saturating at `u128::MAX`).
pub fn count_language(tree: &Node) -> Result<u128, LearnError> {
    Ok(expr_of(tree)?.0.count())
}

/// Every complete sequence of `tree`, or `None` if it has more than `limit`.
pub fn enumerate_language(
    tree: &Node,
    limit: u128,
) -> Result<Option<Vec<Vec<String>>>, LearnError> {
    let (e, a) = expr_of(tree)?;
    Ok(e.enumerate(limit).map(|ws| names_of(&ws, &a)))
}

/// `n` complete sequences of `tree` drawn uniformly, reproducibly from `seed`.
pub fn sample_language(tree: &Node, n: usize, seed: u64) -> Result<Vec<Vec<String>>, LearnError> {
    let (e, a) = expr_of(tree)?;
    Ok(names_of(&e.sample(n, &mut Rng::new(seed)), &a))
}

fn names_of(words: &[Vec<u8>], a: &Alphabet) -> Vec<Vec<String>> {
    words
        .iter()
        .map(|w| w.iter().map(|&o| a.name(o).to_string()).collect())
        .collect()
}

/// `a` and `b` accept exactly the same complete sequences. Exact (by enumeration) when the
/// language has at most [`ENUMERATE_LIMIT`] sequences; above that, [`SAMPLES`] uniformly drawn
/// sequences of each are checked against the other, and the counts must agree.
pub fn same_language(a: &Node, b: &Node) -> Result<bool, LearnError> {
    let mut alphabet = Alphabet::new();
    let ea = Expr::from_node(a, &mut alphabet)?;
    let eb = Expr::from_node(b, &mut alphabet)?;
    Ok(same_language_expr(&ea, &eb))
}

/// [`same_language`] on trees over one alphabet.
pub fn same_language_expr(a: &Expr, b: &Expr) -> bool {
    if a.mask() != b.mask() {
        return false;
    }
    if a.canonical() == b.canonical() {
        return true;
    }
    let count = a.count();
    if count != b.count() {
        return false;
    }
    if let Some(words) = a.enumerate(ENUMERATE_LIMIT) {
        // Equal counts and L(a) within L(b): equal.
        return words.iter().all(|w| b.accepts(w));
    }
    let mut rng = Rng::new(0x5EED);
    a.sample(SAMPLES, &mut rng).iter().all(|w| b.accepts(w))
        && b.sample(SAMPLES, &mut rng).iter().all(|w| a.accepts(w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use teamtree_tree::parse;

    fn t(s: &str) -> Node {
        match parse(s) {
            Ok(n) => n,
            Err(e) => panic!("{s}: {e}"),
        }
    }

    fn acc(tree: &str, seq: &[&str]) -> bool {
        accepts(&t(tree), seq).unwrap_or(false)
    }

    fn pre(tree: &str, seq: &[&str]) -> bool {
        accepts_prefix(&t(tree), seq).unwrap_or(false)
    }

    #[test]
    fn then_and_or_on_hand_cases() {
        let then = "((PLACE a)THEN(PLACE b))";
        assert!(acc(then, &["a", "b"]));
        assert!(!acc(then, &["b", "a"]));
        assert!(!acc(then, &["a"]));
        assert!(!acc(then, &["a", "b", "c"]));
        assert!(!acc(then, &["a", "a", "b"]));

        let and = "((PLACE a)AND(PLACE b))";
        assert!(acc(and, &["a", "b"]) && acc(and, &["b", "a"]));
        assert!(!acc(and, &["a"]));

        let or = "((PLACE a)OR(PLACE b))";
        assert!(acc(or, &["a"]) && acc(or, &["b"]));
        assert!(!acc(or, &["a", "b"]), "OR is exactly one");
        assert!(!acc(or, &[] as &[&str]));

        // THEN: all of left before all of right.
        let nested = "(((PLACE a)AND(PLACE b))THEN((PLACE c)AND(PLACE d)))";
        assert!(acc(nested, &["b", "a", "d", "c"]));
        assert!(!acc(nested, &["a", "c", "b", "d"]));
        // AND interleaves its children's sequences.
        let shuffle = "(((PLACE a)THEN(PLACE b))AND((PLACE c)THEN(PLACE d)))";
        assert!(acc(shuffle, &["a", "c", "b", "d"]));
        assert!(acc(shuffle, &["c", "d", "a", "b"]));
        assert!(!acc(shuffle, &["b", "a", "c", "d"]));
        // OR of THENs: one whole alternative.
        let alt = "(((PLACE a)THEN(PLACE b))OR(PLACE c))";
        assert!(acc(alt, &["a", "b"]) && acc(alt, &["c"]));
        assert!(!acc(alt, &["a"]) && !acc(alt, &["a", "b", "c"]));
        // Unknown objects are never accepted.
        assert!(!acc(then, &["a", "z"]));
    }

    #[test]
    fn prefixes_for_partial_bad_demonstrations() {
        let truth =
            "((((PLACE g)AND(PLACE b))THEN((PLACE y)AND(PLACE p)))THEN((PLACE o)OR(PLACE u)))";
        assert!(pre(truth, &["b"]));
        assert!(pre(truth, &["b", "g", "p"]));
        assert!(
            pre(truth, &["b", "g", "p", "y", "o"]),
            "a complete sequence is a prefix"
        );
        assert!(!pre(truth, &["y"]), "a bar before the legs");
        assert!(!pre(truth, &["b", "y"]), "a bar before the second leg");
        assert!(!pre(truth, &["b", "g", "y", "p", "o", "u"]), "both tops");
        assert!(!pre(truth, &["b", "b"]));
        assert!(pre(truth, &[] as &[&str]));
        assert!(!acc(truth, &["b", "g", "p"]), "a prefix is not complete");
        let or = "(((PLACE a)THEN(PLACE b))OR(PLACE c))";
        assert!(pre(or, &["a"]) && !pre(or, &["b"]) && !pre(or, &["a", "c"]));
    }

    #[test]
    fn counts_match_enumeration_and_known_values() {
        let cases = [
            ("((PLACE a)THEN(PLACE b))", 1u128),
            ("((PLACE a)AND(PLACE b))", 2),
            ("((PLACE a)OR(PLACE b))", 2),
            ("(((PLACE a)THEN(PLACE b))AND((PLACE c)THEN(PLACE d)))", 6),
            ("((PLACE a)AND(PLACE b)AND(PLACE c)AND(PLACE d))", 24),
            (
                "((((PLACE g)AND(PLACE b))THEN((PLACE y)AND(PLACE p)))THEN((PLACE o)OR(PLACE u)))",
                8,
            ),
            ("((((PLACE a)THEN(PLACE b))OR(PLACE c))AND(PLACE d))", 5),
        ];
        for (s, n) in cases {
            let tree = t(s);
            assert_eq!(count_language(&tree).ok(), Some(n), "{s}");
            let words = enumerate_language(&tree, 1000)
                .ok()
                .flatten()
                .unwrap_or_default();
            assert_eq!(words.len() as u128, n, "{s}");
            let mut uniq = words.clone();
            uniq.sort();
            uniq.dedup();
            assert_eq!(uniq.len(), words.len(), "{s}: duplicates");
            for w in &words {
                assert!(accepts(&tree, w).unwrap_or(false), "{s} {w:?}");
            }
            for w in sample_language(&tree, 50, 3).unwrap_or_default() {
                assert!(accepts(&tree, &w).unwrap_or(false), "{s} sampled {w:?}");
            }
        }
        assert_eq!(
            enumerate_language(&t("((PLACE a)AND(PLACE b)AND(PLACE c))"), 5).ok(),
            Some(None)
        );
    }

    #[test]
    fn same_language_is_about_sequences_not_shape() {
        let same = |a: &str, b: &str| same_language(&t(a), &t(b)).unwrap_or(false);
        let truth =
            "((((PLACE g)AND(PLACE b))THEN((PLACE y)AND(PLACE p)))THEN((PLACE o)OR(PLACE u)))";
        assert!(same(
            truth,
            "(((PLACE b)AND(PLACE g))THEN(((PLACE p)AND(PLACE y))THEN((PLACE u)OR(PLACE o))))"
        ));
        assert!(same(
            truth,
            "(((PLACE g)AND(PLACE b))THEN((PLACE y)AND(PLACE p))THEN((PLACE o)OR(PLACE u)))"
        ));
        // The seed's Fig. 6.2(c) rows 5 and 9: judged correct by eye, but a larger language.
        assert!(!same(
            truth,
            "((((PLACE b)THEN(PLACE p))AND((PLACE g)THEN(PLACE y)))THEN((PLACE u)OR(PLACE o)))"
        ));
        assert!(!same(
            truth,
            "(((PLACE g)AND(PLACE b))THEN((PLACE u)OR((PLACE y)AND(PLACE p))))"
        ));
        assert!(!same(
            "((PLACE a)THEN(PLACE b))",
            "((PLACE b)THEN(PLACE a))"
        ));
        assert!(!same(
            "((PLACE a)THEN(PLACE b))",
            "((PLACE a)THEN(PLACE c))"
        ));
        // Same count, different sequences.
        assert!(!same(
            "(((PLACE a)THEN(PLACE b))AND(PLACE c))",
            "(((PLACE a)AND(PLACE b))THEN(PLACE c))"
        ));
        assert!(same_language(
            &t("((PLACE a)WHILE(PLACE b))"),
            &t("((PLACE a)AND(PLACE b))")
        )
        .is_err());
    }

    #[test]
    fn large_languages_are_compared_by_sampling() {
        let objs: Vec<String> = (0..12).map(|i| format!("(PLACE o{i})")).collect();
        let all_and = format!("({})", objs.join("AND"));
        let mut swapped = objs.clone();
        swapped.swap(0, 11);
        let other_and = format!("({})", swapped.join("AND"));
        let a = t(&all_and);
        assert!(count_language(&a).unwrap_or(0) > ENUMERATE_LIMIT);
        assert!(same_language(&a, &t(&other_and)).unwrap_or(false));
        // One THEN hidden among the ANDs: same objects, half the sequences.
        let partly = format!("(({}THEN{})AND{})", objs[0], objs[1], objs[2..].join("AND"));
        let partly = format!("({partly})");
        assert!(!same_language(&a, &t(&partly)).unwrap_or(true));
    }
}
