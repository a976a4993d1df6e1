# Tabletop assembly (seed Fig. 6.3): two legs, then two bars, then one of two tops. Two arms and
# a stubborn person who never yields in a dialogue; the left gripper lets go once (an injected
# fault, the first time it holds something after 6 s) and the team recovers. With the
# time-aware allocation (the default) the person, faster at every step of this chain, builds it
# alone and the arms never hold anything; `teamtree run examples/tabletop.scenario.yaml
# --allocation seed` shows the seed's team, the drop and its dialogue.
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
  # Stacked so that physics can hold it: each bar lies on a leg, the top on both bars.
  - { name: blue_leg, color: blue, size: [0.05, 0.04, 0.04], pose: [0.05, 0.30, 0.04], target: [-0.14, 0.0, 0.04] }
  - { name: green_leg, color: green, size: [0.05, 0.04, 0.04], pose: [0.05, -0.30, 0.04], target: [-0.06, 0.0, 0.04] }
  - { name: yellow_bar, color: yellow, size: [0.05, 0.04, 0.02], pose: [0.0, 0.22, 0.04], target: [-0.14, 0.0, 0.08] }
  - { name: pink_bar, color: pink, size: [0.05, 0.04, 0.02], pose: [0.0, -0.22, 0.04], target: [-0.06, 0.0, 0.08] }
  - { name: orange_top, color: orange, size: [0.15, 0.04, 0.02], pose: [-0.10, 0.30, 0.04], target: [-0.10, 0.0, 0.10] }
  - { name: purple_top, color: purple, size: [0.15, 0.04, 0.02], pose: [-0.10, -0.30, 0.04], target: [-0.10, 0.0, 0.10] }
faults:
  - { at: 6.0, agent: left, kind: drop }
