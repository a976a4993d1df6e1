# Synthetic table observations for `teamtree calibrate table`: 12 points measured on the
# table top in the base frame (1 mm noise per coordinate, seed 1). The first point is the
# table origin, the second lies along its x axis.
# ground truth: table in base: xyz [0.8000, 0.1000, -0.2500] m, rpy [1.15, -0.57, 17.19] deg
frame: table
parent: base
points:
  - [0.8020, 0.1008, -0.2485]
  - [1.3729, 0.2798, -0.2449]
  - [0.8870, 0.3315, -0.2445]
  - [1.2683, 0.1982, -0.2471]
  - [0.7910, 0.3181, -0.2448]
  - [1.1795, 0.2378, -0.2444]
  - [0.6626, 0.3037, -0.2450]
  - [0.7966, 0.1873, -0.2455]
  - [0.8548, 0.1427, -0.2490]
  - [0.9243, -0.1394, -0.2543]
  - [0.9322, 0.4059, -0.2420]
  - [0.9440, 0.4660, -0.2419]
