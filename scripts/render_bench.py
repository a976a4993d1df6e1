#!/usr/bin/env python3
"""MuJoCo's own Python renderer on a scene teamtree wrote (`teamtree bench render --mjcf FILE`):
colour + depth per frame, for the comparison `teamtree bench render` prints. EGL offscreen
(MUJOCO_GL=egl; Mesa's llvmpipe without a GPU).

  python3 scripts/render_bench.py SCENE.xml --camera kinect --size 320x240 --frames 60
"""

import argparse
import json
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")
import mujoco  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("mjcf")
    p.add_argument("--camera", default=None, help="camera name (default: the first)")
    p.add_argument("--size", default="320x240")
    p.add_argument("--frames", type=int, default=60)
    a = p.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    model = mujoco.MjModel.from_xml_path(a.mjcf)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = a.camera if a.camera is not None else 0
    rgb = mujoco.Renderer(model, height=h, width=w)
    depth = mujoco.Renderer(model, height=h, width=w)
    depth.enable_depth_rendering()
    for _ in range(3):  # warm-up
        rgb.update_scene(data, camera=cam)
        rgb.render()
    t0 = time.perf_counter()
    for _ in range(a.frames):
        mujoco.mj_step(model, data)
        rgb.update_scene(data, camera=cam)
        rgb.render()
        depth.update_scene(data, camera=cam)
        depth.render()
    dt = (time.perf_counter() - t0) / a.frames
    print(json.dumps({"renderer": "mujoco-python " + mujoco.__version__, "width": w,
                      "height": h, "ms_per_frame": dt * 1e3, "fps": 1.0 / dt}))


if __name__ == "__main__":
    main()
