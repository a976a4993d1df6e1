# Tea making (seed chapter 7's "I am thirsty" skill): the cup first, then tea and sugar in any
# order. Baxter's two arms and a greedy person who takes the nearest thing nobody is on.
name: tea making
tree: "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))"
agents:
  robots:
    - { name: left, arm: left }
    - { name: right, arm: right }
  humans:
    - { name: human1, policy: greedy, speed: 0.4, start_after: 0.5, rest: [0.45, 0.0, 0.10] }
objects:
  - { name: cup, color: white, size: [0.08, 0.08, 0.10], pose: [0.0, -0.25, 0.04], target: [-0.05, 0.0, 0.04] }
  - { name: tea, color: green, size: [0.05, 0.05, 0.08], pose: [0.05, 0.30, 0.04], target: [-0.10, 0.10, 0.04] }
  - { name: sugar, color: white, size: [0.05, 0.05, 0.05], pose: [-0.05, 0.25, 0.04], target: [-0.10, -0.10, 0.04] }
