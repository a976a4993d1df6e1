# Tabletop assembly (seed Fig. 6.3): two legs, then two bars, then one of two tops. Two arms and
# a stubborn person who never yields in a dialogue; the left gripper lets go once (an injected
# fault) and the team recovers.
name: tabletop assembly
tree:
  then:
    - and:
        - place: blue_leg
        - place: green_leg
    - and:
        - place: yellow_bar
        - place: pink_bar
    - or:
        - place: orange_top
        - place: purple_top
agents:
  robots:
    - { name: left, arm: left }
    - { name: right, arm: right }
  humans:
    - { name: human1, policy: stubborn, speed: 0.35, start_after: 1.0, rest: [0.45, 0.0, 0.10] }
objects:
  - { name: blue_leg, color: blue, pose: [0.05, 0.30, 0.04], target: [-0.10, 0.05, 0.04] }
  - { name: green_leg, color: green, pose: [0.05, -0.30, 0.04], target: [-0.10, -0.05, 0.04] }
  - { name: yellow_bar, color: yellow, pose: [0.0, 0.25, 0.04], target: [-0.05, 0.0, 0.06] }
  - { name: pink_bar, color: pink, pose: [0.0, -0.25, 0.04], target: [-0.15, 0.0, 0.06] }
  - { name: orange_top, color: orange, pose: [-0.05, 0.30, 0.04], target: [-0.10, 0.0, 0.10] }
  - { name: purple_top, color: purple, pose: [-0.05, -0.30, 0.04], target: [-0.10, 0.0, 0.10] }
faults:
  - { at: 6.0, agent: left, kind: drop }
