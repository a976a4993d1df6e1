# Sandwich making: bread, then meat OR lettuce, then the top bread, stacked on the plate.
# A slow person (half speed, longer pauses) works with the left arm; the unchosen OR filling
# stays where it was.
name: sandwich
tree: "((PLACE bread1)THEN((PLACE meat)OR(PLACE lettuce))THEN(PLACE bread2))"
agents:
  robots:
    - { name: left, arm: left }
  humans:
    - { name: human1, policy: slow, speed: 0.4, think: 0.5, start_after: 1.0, answers: { lettuce: no }, rest: [0.45, -0.20, 0.10] }
objects:
  - { name: bread1, color: tan, size: [0.10, 0.10, 0.02], pose: [0.0, 0.30, 0.04], target: [-0.05, 0.10, 0.04] }
  - { name: meat, color: pink, size: [0.09, 0.09, 0.01], pose: [0.05, 0.20, 0.04], target: [-0.05, 0.10, 0.06] }
  - { name: lettuce, color: green, size: [0.09, 0.09, 0.01], pose: [0.05, -0.15, 0.04], target: [-0.05, 0.10, 0.06] }
  - { name: bread2, color: tan, size: [0.10, 0.10, 0.02], pose: [-0.05, 0.30, 0.04], target: [-0.05, 0.10, 0.08] }
