# The seed's tea-table task (chapter 4, Fig. 4.5) for Baxter's two arms alone, laid out so that
# it can be done in physics: every object's start clears every other object's target (in
# tea_table.scenario.yaml the cup's target overlaps the apple's start, which the person moves
# away first). Used by `teamtree twin serve` and its end-to-end test with two
# `teamtree agent --robot baxter` processes.
name: tea table (two arms)
tree: "(((PLACE cup)AND(PLACE teapot))THEN((PLACE apple)AND(PLACE burger)))"
agents:
  robots:
    - { name: left, arm: left }
    - { name: right, arm: right }
objects:
  - { name: cup, color: white, size: [0.08, 0.08, 0.10], pose: [0.0, 0.30, 0.04], target: [-0.10, 0.15, 0.04] }
  - { name: teapot, color: blue, size: [0.15, 0.12, 0.15], pose: [0.05, -0.30, 0.04], target: [-0.10, -0.15, 0.04] }
  - { name: apple, color: red, size: [0.07, 0.07, 0.07], pose: [0.10, 0.20, 0.04], target: [0.05, 0.35, 0.04] }
  - { name: burger, color: brown, size: [0.10, 0.10, 0.06], pose: [0.0, -0.20, 0.04], target: [0.05, -0.35, 0.04] }
dialogue: human
backend: mujoco
camera: { mode: oracle, notice: 0.3 }
seed: 1
