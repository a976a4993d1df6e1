# Synthetic observations for `teamtree calibrate camera`, fixed camera: 24 markers at known
# positions in the base frame (1 mm noise) and where the camera sees them (1 px noise, seed 1).
# ground truth: camera in base: xyz [0.4500, 0.0500, 0.3500] m, rpy [-147.40, 3.09, -102.95] deg
frame: camera
parent: base
intrinsics: {fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0}
markers:
  - {id: m0, position: [0.8604, 0.1726, 0.0410], pixel: [71.83, 57.21]}
  - {id: m1, position: [0.8419, -0.0442, -0.1979], pixel: [351.15, 202.98]}
  - {id: m2, position: [0.8335, 0.1488, -0.2369], pixel: [187.75, 262.04]}
  - {id: m3, position: [0.9168, 0.2536, -0.0367], pixel: [19.14, 103.82]}
  - {id: m4, position: [0.5985, 0.0760, -0.2041], pixel: [289.37, 444.11]}
  - {id: m5, position: [0.8633, -0.2668, -0.2024], pixel: [527.45, 147.36]}
  - {id: m6, position: [0.6722, -0.0536, 0.0160], pixel: [422.20, 207.71]}
  - {id: m7, position: [1.0134, -0.3508, -0.1562], pixel: [550.30, 24.54]}
  - {id: m8, position: [0.7628, -0.2434, -0.0604], pixel: [589.04, 130.08]}
  - {id: m9, position: [0.8108, -0.1990, -0.1926], pixel: [491.19, 189.02]}
  - {id: m10, position: [0.9133, -0.3253, -0.2238], pixel: [550.93, 122.08]}
  - {id: m11, position: [0.6892, -0.1786, -0.0971], pixel: [543.73, 237.91]}
  - {id: m12, position: [0.9481, 0.1913, -0.1653], pixel: [127.30, 154.19]}
  - {id: m13, position: [1.0595, 0.2030, -0.1572], pixel: [110.84, 86.24]}
  - {id: m14, position: [0.9531, 0.2587, -0.1303], pixel: [52.63, 143.28]}
  - {id: m15, position: [0.5859, -0.0138, 0.0446], pixel: [407.65, 313.30]}
  - {id: m16, position: [0.8694, 0.2957, -0.2244], pixel: [58.81, 255.73]}
  - {id: m17, position: [0.6476, -0.1061, -0.1121], pixel: [476.48, 303.12]}
  - {id: m18, position: [0.6620, -0.0240, 0.0049], pixel: [378.00, 234.08]}
  - {id: m19, position: [0.6937, 0.0995, -0.1015], pixel: [226.73, 303.81]}
  - {id: m20, position: [0.7098, 0.0272, -0.2292], pixel: [315.35, 329.05]}
  - {id: m21, position: [0.7252, -0.0528, 0.0388], pixel: [398.54, 124.12]}
  - {id: m22, position: [0.5946, 0.1580, -0.0143], pixel: [130.70, 405.14]}
  - {id: m23, position: [0.6682, -0.0544, 0.0035], pixel: [424.26, 220.11]}
