# POUR (seed chapter 7, Fig. 7.5): the cup first, then the arm takes the tea, carries it over the
# cup, tilts it 57 degrees and back (the pour), and sets it down at its target. `pour_into` names
# what an object pours into. Nothing flows in the twin: the tilt is the motion a real arm makes.
name: tea pour
tree: "((PLACE cup)THEN(POUR tea))"
agents:
  robots:
    - { name: left, arm: left }
objects:
  - { name: cup, color: white, size: [0.08, 0.08, 0.10], pose: [0.0, 0.30, 0.04], target: [-0.05, 0.15, 0.04] }
  - { name: tea, color: green, size: [0.05, 0.05, 0.08], pose: [0.05, 0.35, 0.04], target: [0.05, 0.25, 0.04], pour_into: cup }
