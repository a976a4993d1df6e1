# The tabletop of seed Fig. 6.3, taught by demonstration: six colored parts (two legs, two bars,
# two tops). `teamtree demo` uses the table and the parts (start poses, targets, colors for the
# camera); `teamtree learn --confirm --execute` runs the learned tree in place of the tree below,
# which is the hand-written ground truth (examples/fig6_2_truth.tree), so `teamtree run` of this
# file shows what the learned tree should do.
#   teamtree demo examples/tabletop_demo.scenario.yaml --script examples/tabletop_demo.script.yaml --out demos.yaml
#   echo yes | teamtree learn demos.yaml --confirm --execute examples/tabletop_demo.scenario.yaml
# The two tops lie at the far edge of the table, out of both arms' reach (as in Fig. 6.3i-k,
# where the robot asks the person to bring them).
# Execution runs on the kinematic twin: the parts' targets are the seed's layout, not a stack
# that physics can hold (see examples/tabletop.scenario.yaml for one that it can). Capture
# works on both (`teamtree demo ... --backend mujoco [--camera render]`).
name: tabletop assembly
backend: kinematic
tree: "((((PLACE green_leg)AND(PLACE blue_leg))THEN((PLACE yellow_bar)AND(PLACE pink_bar)))THEN((PLACE orange_top)OR(PLACE purple_top)))"
agents:
  robots:
    - { name: left, arm: left }
    - { name: right, arm: right }
  humans:
    - { name: human1, policy: greedy, speed: 0.35, start_after: 3.0, think: 1.5, rest: [0.45, 0.0, 0.10] }
objects:
  - { name: blue_leg, color: blue, pose: [0.05, 0.30, 0.04], target: [-0.10, 0.06, 0.04] }
  - { name: green_leg, color: green, pose: [0.05, -0.30, 0.04], target: [-0.10, -0.06, 0.04] }
  - { name: yellow_bar, color: yellow, pose: [-0.05, 0.25, 0.04], target: [-0.02, 0.06, 0.04] }
  - { name: pink_bar, color: pink, pose: [-0.05, -0.25, 0.04], target: [-0.02, -0.06, 0.04] }
  - { name: orange_top, color: orange, pose: [0.35, 0.20, 0.04], target: [-0.06, 0.0, 0.12] }
  - { name: purple_top, color: purple, pose: [0.35, -0.20, 0.04], target: [-0.06, 0.0, 0.12] }
