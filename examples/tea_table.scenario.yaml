# The seed's tea-table task (chapter 4, Fig. 4.5): Baxter's two arms and one person.
# The person follows a script to force both collisions of Fig. 4.5: on the cup they let the
# robot finish ("Yes"); on the apple they keep it ("No") and the robot yields. The apple stands
# clear of the cup's start and target (boxes of 7 and 8 cm: centres 9 cm apart in y from the
# start, 10 cm in x from the target), so nothing is pushed when the cup goes or arrives.
name: tea table
# The seed's allocation (claim the best-potential step at once), as in Fig. 4.5: the
# time-aware default would leave the cup and apple to the faster person and no collision
# would happen (`teamtree bench scenarios --allocation time` measures it that way).
allocation: seed
tree: "(((PLACE cup)AND(PLACE teapot))THEN((PLACE apple)AND(PLACE burger)))"
agents:
  robots:
    - { name: left, arm: left }
    - { name: right, arm: right }
  humans:
    - name: human1
      policy: follow-script
      script: [cup, apple]
      answers: { cup: yes, apple: no }
      speed: 0.4
      start_after: 2.0
      think: 0.5
      rest: [0.45, 0.25, 0.10]
objects:
  - { name: cup, color: white, size: [0.08, 0.08, 0.10], pose: [0.0, 0.30, 0.04], target: [-0.10, 0.15, 0.04] }
  - { name: teapot, color: blue, size: [0.15, 0.12, 0.15], pose: [0.05, -0.30, 0.04], target: [-0.10, -0.15, 0.04] }
  - { name: apple, color: red, size: [0.07, 0.07, 0.07], pose: [0.0, 0.21, 0.04], target: [0.05, 0.35, 0.04] }
  - { name: burger, color: brown, size: [0.10, 0.10, 0.06], pose: [0.0, -0.20, 0.04], target: [0.05, -0.35, 0.04] }
dialogue: human
backend: mujoco
camera: { mode: oracle, notice: 0.3 }
seed: 1
