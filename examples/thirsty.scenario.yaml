# Seed chapter 7 on the twin: the person says "I am thirsty"; the robot relates the words to the
# objects on the table (WordNet + the commonsense table), chooses tea making, confirms and
# refines it ("Do you want tea?" - "Yes" - "... sugar ...?" - "No"), and makes tea without sugar.
name: thirsty
request:
  by: human1
  utterance: "I am thirsty"
  skills: skills.yaml
  answers: ["yes", "no"]
agents:
  robots:
    - { name: left, arm: left }
    - { name: right, arm: right }
  humans:
    - { name: human1, policy: greedy, speed: 0.4, start_after: 1000.0 }
objects:
  - { name: cup, size: [0.08, 0.08, 0.10], pose: [0.0, 0.30, 0.04], target: [-0.10, 0.15, 0.04] }
  - { name: tea, size: [0.06, 0.06, 0.08], pose: [0.05, -0.30, 0.04], target: [-0.10, -0.05, 0.04] }
  - { name: sugar, size: [0.06, 0.06, 0.08], pose: [0.05, -0.15, 0.04], target: [0.05, -0.15, 0.04] }
  - { name: bread1, size: [0.10, 0.10, 0.03], pose: [0.10, 0.20, 0.04], target: [0.10, 0.20, 0.04] }
  - { name: meat, size: [0.08, 0.08, 0.03], pose: [0.12, 0.05, 0.04], target: [0.12, 0.05, 0.04] }
  - { name: lettuce, size: [0.08, 0.08, 0.03], pose: [0.12, -0.05, 0.04], target: [0.12, -0.05, 0.04] }
  - { name: bread2, size: [0.10, 0.10, 0.03], pose: [0.10, -0.25, 0.04], target: [0.10, -0.25, 0.04] }
