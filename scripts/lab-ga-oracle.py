#!/usr/bin/env python3
"""Score genes and run whole GA runs with the lab's own code, for planner/learn/tests/data/.

The lab's repository (anima-unr/Distributed_Collaborative_Task_Tree_GA_learning_executing)
carries no licence, so none of its code is in teamtree; this script imports it from a checkout:

    python3 scripts/lab-ga-oracle.py PATH/TO/CHECKOUT > planner/learn/tests/data/lab_ga_scores.txt

    python3 scripts/lab-ga-oracle.py PATH/TO/CHECKOUT runs > planner/learn/tests/data/lab_ga_runs.txt

It needs numpy (and DEAP for `runs`). For each demonstration set it draws genes over the rules stored so far (a fixed
numpy seed, biased toward recent rules so deep rules are scored too), calls the lab's
`task_ops.taskFitness` on each in order, and writes the score and the rule number the gene was
stored under (-1 if not). planner/learn/tests/lab_ga.rs replays the same genes through
`teamtree_learn::seed_ga::RuleBook` and requires the same numbers.

    python3 scripts/lab-ga-oracle.py PATH/TO/CHECKOUT rates FIRST LAST

`rates` runs the unmodified program under its own random numbers (`np.random.seed(s)`,
`random.seed(s)` for s in FIRST..LAST) and prints, per seed, the tree and whether its language
is Fig. 6.2's truth (about 45 s per seed here; 34 of seeds 0..40 on 2026-12-18).
`teamtree learn --method seed-ga --lab-random` makes the same draws (planner/learn/src/mt19937.rs)
and must end each seed with the same tree (planner/learn/tests/lab_ga.rs).

`runs` runs the lab's `hierarchicalGA.main_algo` on Fig. 6.2 (its ROS, speech and display
imports stubbed) with numpy's and Python's random draws replaced by teamtree's generator
(xoshiro256** seeded by SplitMix64; `below` by rejection, `unit` from 53 bits), so a seed means
the same draws in both programs; it writes the number of rules stored and the tree per seed.
`runs FIRST LAST` does the same at the lab's defaults (population 1 000, 20 generations) for
seeds FIRST..LAST and adds whether the tree's language is the truth's.
"""
import os
import sys

import numpy as np

SETS = [
    ("fig6_2",
     [[0, 1, 2, 3, 4], [0, 1, 3, 2, 5], [1, 0, 3, 2, 4]],
     [[3, 5, 2, 0, 1], [2, 3, 4, 0, 1]], 6),
    # (((o0 THEN o1) AND (o2 OR o3)) THEN ((o4 AND o5) THEN (o6 OR o7))), partial bad ones.
    ("eight_objects",
     [[0, 1, 2, 4, 5, 6], [2, 0, 1, 5, 4, 7], [0, 3, 1, 4, 5, 7], [3, 0, 1, 5, 4, 6]],
     [[1, 0, 2, 4, 5, 6], [0, 1, 2, 3, 4, 5, 6], [4, 5, 0, 1], [0, 1, 6]], 8),
]
GENES = 3000


def main():
    src = os.path.join(sys.argv[1], "launching_file_from_web", "src")
    sys.path.insert(0, src)
    import task_ops

    print("# Scores from the lab's task_ops.taskFitness (scripts/lab-ga-oracle.py).")
    print("# demos NAME OBJECTS / good ... / bad ... / gene LEFT OP RIGHT SCORE STORED_AS")
    for name, good, bad, n in SETS:
        for attr in ("rule_dict", "funct_dict", "bad_funct_dict", "child_dict",
                     "constraints_dict"):
            setattr(task_ops, attr, {})
        task_ops.last_rule_number = 0
        task_ops.SAVE_THRESH = len(good)
        task_ops.initRules(n)
        print(f"demos {name} {n}")
        for g in good:
            print("good", *g)
        for b in bad:
            print("bad", *b)
        rng = np.random.RandomState(17)
        for _ in range(GENES):
            last = task_ops.get_last_rule_number() + 1
            def draw():
                if last > n and rng.random_sample() < 0.5:
                    low = max(n, last - max(1, last // 5))
                    return int(rng.randint(low, last))
                return int(rng.randint(last))
            left, op, right = draw(), "TAO"[rng.randint(3)], draw()
            score = task_ops.taskFitness((left, op, right), good, bad)
            key = f"{left}{op}{right}"
            stored = task_ops.funct_dict[key][1] if key in task_ops.funct_dict else -1
            print("gene", left, op, right, int(score), stored)


M64 = (1 << 64) - 1


class Rng:
    """teamtree_learn::Rng, bit for bit."""

    def __init__(self, seed):
        st, self.s = seed, []
        for _ in range(4):
            st = (st + 0x9E3779B97F4A7C15) & M64
            z = st
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
            self.s.append(z ^ (z >> 31))

    def next(self):
        s = self.s
        rotl = lambda x, k: ((x << k) | (x >> (64 - k))) & M64
        result = (rotl((s[1] * 5) & M64, 7) * 9) & M64
        t = (s[1] << 17) & M64
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        return result

    def below(self, n):
        zone = M64 - (M64 % n)
        while True:
            v = self.next()
            if v < zone:
                return v % n

    def unit(self):
        return (self.next() >> 11) * (1.0 / (1 << 53))


RUNS = [(seed, 200, 10) for seed in range(6)] + [(seed, 1000, 20) for seed in range(4)]


def lab_modules():
    """Import the lab's hierarchicalGA with its ROS, speech and display imports stubbed."""
    import types

    src = os.path.join(sys.argv[1], "launching_file_from_web", "src")
    sys.path.insert(0, src)
    for name in ("rospy", "sound_play", "sound_play.libsoundplay", "std_msgs", "std_msgs.msg",
                 "PIL", "parse_task_tree", "reorder", "publishing_command",
                 "publishing_command_display", "GoogleSpeechToText"):
        sys.modules[name] = types.ModuleType(name)
    sys.modules["rospy"].Publisher = lambda *a, **k: types.SimpleNamespace(publish=print)
    sys.modules["sound_play.libsoundplay"].SoundClient = object
    sys.modules["std_msgs.msg"].String = str
    for name in ("Image", "ImageDraw", "ImageFont"):
        setattr(sys.modules["PIL"], name, None)
    sys.modules["GoogleSpeechToText"].say = print
    import hierarchicalGA as hga
    import task_ops

    hga.time = types.SimpleNamespace(time=lambda: 0.0, sleep=lambda s: None)
    return hga, task_ops


def reset(task_ops):
    task_ops.string, task_ops.last_rule_number = [], 0
    for attr in ("rule_dict", "funct_dict", "bad_funct_dict", "child_dict", "constraints_dict"):
        setattr(task_ops, attr, {})


def language(tree):
    """The complete sequences of a tree in the lab's notation, (THEN(PLACE a)(PLACE b))."""
    import itertools

    pos = 0

    def node():
        nonlocal pos
        pos += 1  # "("
        if tree.startswith("PLACE ", pos):
            end = tree.index(")", pos)
            name, pos = tree[pos + 6:end], end + 1
            return {(name,)}
        op = next(o for o in ("THEN", "AND", "OR") if tree.startswith(o, pos))
        pos += len(op)
        a, b = node(), node()
        pos += 1  # ")"
        if op == "THEN":
            return {x + y for x in a for y in b}
        if op == "OR":
            return a | b
        out = set()
        for x in a:
            for y in b:
                for at in itertools.combinations(range(len(x) + len(y)), len(x)):
                    xs, ys = iter(x), iter(y)
                    out.add(tuple(next(xs) if k in at else next(ys)
                                  for k in range(len(x) + len(y))))
        return out

    return node()


TRUTH = "(THEN(THEN(AND(PLACE green_leg)(PLACE blue_leg))(AND(PLACE yellow_bar)(PLACE pink_bar)))(OR(PLACE orange_top)(PLACE purple_top)))"


def rates(first, last):
    import contextlib
    import io
    import random
    import tempfile

    hga, task_ops = lab_modules()
    draw = np.random.randint
    # numpy 2 refuses int() of the one-element arrays the lab's size=1 draws return.
    np.random.randint = lambda n, size=None: draw(n)
    os.chdir(tempfile.mkdtemp())
    truth, correct = language(TRUTH), 0
    for seed in range(first, last):
        reset(task_ops)
        np.random.seed(seed)
        random.seed(seed)
        with contextlib.redirect_stdout(io.StringIO()):
            hga.main_algo()
        tree = hga.str_tree.strip()
        ok = language(tree) == truth
        correct += ok
        print(seed, ok, tree, flush=True)
    print(f"# {correct} of {last - first} learned the truth's language")


def runs(cases=None):
    import contextlib
    import io
    import random
    import tempfile

    hga, task_ops = lab_modules()
    os.chdir(tempfile.mkdtemp())  # main_algo writes output.txt into the working directory
    rng = None
    np.random.randint = lambda n, size=None: rng.below(int(n))
    np.random.random = lambda: rng.unit()
    random.random = lambda: rng.unit()
    random.randint = lambda a, b: a + rng.below(b - a + 1)
    truth, correct = language(TRUTH), 0
    print("# Whole runs of the lab's hierarchicalGA.main_algo on Fig. 6.2 under teamtree's Rng")
    print("# (scripts/lab-ga-oracle.py runs): seed population generations rules tree"
          + ("" if cases is None else " truth"))
    for seed, population, generations in cases or RUNS:
        hga.pop_size, hga.NUM_ITERS = population, generations
        reset(task_ops)
        rng = Rng(seed)
        with contextlib.redirect_stdout(io.StringIO()):
            hga.main_algo()
        tree = hga.str_tree.strip()
        if cases is None:
            print(seed, population, generations, len(task_ops.rule_dict), tree)
            continue
        ok = language(tree) == truth
        correct += ok
        print(seed, population, generations, len(task_ops.rule_dict), tree, ok, flush=True)
    if cases is not None:
        print(f"# {correct} of {len(cases)} learned the truth's language")


if __name__ == "__main__":
    if sys.argv[2:] == ["runs"]:
        runs()
    elif sys.argv[2:3] == ["runs"]:
        runs([(seed, 1000, 20) for seed in range(int(sys.argv[3]), int(sys.argv[4]))])
    elif sys.argv[2:3] == ["rates"]:
        rates(int(sys.argv[3]), int(sys.argv[4]))
    else:
        main()
