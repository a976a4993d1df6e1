# The tea table (Fig. 4.5) as a fixed workcell for `teamtree agent --robot baxter --world`:
# where each object stands and where it goes, in the table frame (x forward, y left, z up,
# metres, origin on the table top), and where the table frame sits in Baxter's base frame.
# The same poses as examples/tea_table.scenario.yaml.
frame: table
table_in_base: [0.65, 0.0, -0.20]
objects:
  - { name: cup, at: [0.0, 0.30, 0.04], target: [-0.10, 0.15, 0.04] }
  - { name: teapot, at: [0.05, -0.30, 0.04], target: [-0.10, -0.15, 0.04] }
  - { name: apple, at: [0.0, 0.21, 0.04], target: [0.05, 0.35, 0.04] }
  - { name: burger, at: [0.0, -0.20, 0.04], target: [0.05, -0.35, 0.04] }
