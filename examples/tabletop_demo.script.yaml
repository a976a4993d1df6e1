# What the simulated teacher does in `teamtree demo` for the tabletop of seed Fig. 6.3: the
# demonstrations of Fig. 6.2(b) (three good, two bad), and one the person declines ("No"),
# which is skipped and noted in DEMOS.yaml. The robot records what it sees, not this list.
#   teamtree demo examples/tabletop_demo.scenario.yaml --script examples/tabletop_demo.script.yaml --out demos.yaml
task: assemble this tabletop
person: { name: human1, speed: 0.6, rest: [0.45, 0.0, 0.10] }
demos:
  - good: [blue_leg, green_leg, yellow_bar, pink_bar, orange_top]
  - good: [blue_leg, green_leg, pink_bar, yellow_bar, purple_top]
  - good: [green_leg, blue_leg, yellow_bar, pink_bar, purple_top]
    ready: "No, not now"
  - good: [green_leg, blue_leg, pink_bar, yellow_bar, orange_top]
  - bad: [pink_bar, purple_top, yellow_bar, blue_leg, green_leg]
  - bad: [yellow_bar, pink_bar, orange_top, blue_leg, green_leg]
