# Clearing a table with the seed's slow person (issue 16): the same eight things, bins and tree as
# clear_table.scenario.yaml, the person of the `slow` policy. With the greedy person of
# clear_table (about 1.7 s a thing, nearly five times one arm's pace) no allocation can finish
# more than 1.21x sooner than the person alone (`teamtree bench scenarios`: best speed-up); with a
# slower person the arms' share counts, and the team should beat anyone alone by more.
name: clear table, slow person
tree: "((((PLACE plate1)THEN(PLACE cup1))AND((PLACE plate2)THEN(PLACE cup2)))AND(((PLACE plate3)THEN(PLACE cup3))AND((PLACE plate4)THEN(PLACE cup4))))"
agents:
  robots:
    - { name: left, arm: left }
    - { name: right, arm: right }
  humans:
    - { name: human1, policy: slow, speed: 0.4, start_after: 0.5, think: 0.5, rest: [0.45, 0.0, 0.10] }
objects:
  # Left bin (y = +0.33): plate1 and plate2 side by side, each cup on its plate.
  - { name: plate1, color: blue, size: [0.05, 0.04, 0.02], pose: [0.10, 0.15, 0.04], target: [-0.05, 0.33, 0.04] }
  - { name: cup1, color: white, size: [0.04, 0.04, 0.04], pose: [0.15, 0.10, 0.04], target: [-0.05, 0.33, 0.07] }
  - { name: plate2, color: green, size: [0.05, 0.04, 0.02], pose: [0.00, 0.15, 0.04], target: [0.07, 0.33, 0.04] }
  - { name: cup2, color: yellow, size: [0.04, 0.04, 0.04], pose: [0.05, 0.10, 0.04], target: [0.07, 0.33, 0.07] }
  # Right bin (y = -0.33).
  - { name: plate3, color: red, size: [0.05, 0.04, 0.02], pose: [0.10, -0.15, 0.04], target: [-0.05, -0.33, 0.04] }
  - { name: cup3, color: pink, size: [0.04, 0.04, 0.04], pose: [0.15, -0.10, 0.04], target: [-0.05, -0.33, 0.07] }
  - { name: plate4, color: orange, size: [0.05, 0.04, 0.02], pose: [0.00, -0.15, 0.04], target: [0.07, -0.33, 0.04] }
  - { name: cup4, color: purple, size: [0.04, 0.04, 0.04], pose: [0.05, -0.10, 0.04], target: [0.07, -0.33, 0.07] }
