#!/usr/bin/env python3
"""Baxter's ROS 2 topics through Cyclone DDS (pip `cyclonedds`): a DDS that is not RustDDS.

Two roles, each printing one JSON line of what it saw and exiting 0 only when its checks pass:

  client --domain N   a client of a robot (the emulator, the twin, or a real Baxter behind
                      ros1_bridge): reads both /robot/joint_states publishers and /robot/state,
                      calibrates and closes the left gripper by the SDK's acknowledgement rule,
                      streams JointCommands that move left_s0, and reads a camera image.
  robot --domain N    a minimal robot for teamtree's driver: follows position commands at the
                      speed ratio it is sent, publishes the arm and finger joint states, the
                      AssemblyState (enabled on request) and gripper states that acknowledge
                      each command by sender and sequence; runs until its stdin closes.
  camera --domain N   a Kinect-like camera: rgb8 colour, registered 16UC1 depth and CameraInfo
                      under --camera-ns (kinect2_bridge's names), best effort; until stdin closes.

Types are declared here with the DDS names rmw gives ROS 2 messages
(`pkg::msg::dds_::Name_`), field for field as the .msg files in drivers/msg.
DDS stays on loopback: run it in a loopback-only network namespace (the tests do).
"""

import argparse
import json
import math
import sys
import threading
import time
from dataclasses import dataclass, field

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint16, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header = field(default_factory=Header)
    name: sequence[str] = field(default_factory=list)
    position: sequence[float64] = field(default_factory=list)
    velocity: sequence[float64] = field(default_factory=list)
    effort: sequence[float64] = field(default_factory=list)


@dataclass
class JointCommand(IdlStruct, typename="baxter_core_msgs::msg::dds_::JointCommand_"):
    mode: int32 = 1
    command: sequence[float64] = field(default_factory=list)
    names: sequence[str] = field(default_factory=list)


@dataclass
class AssemblyState(IdlStruct, typename="baxter_core_msgs::msg::dds_::AssemblyState_"):
    ready: bool = False
    enabled: bool = False
    stopped: bool = False
    error: bool = False
    estop_button: uint8 = 0
    estop_source: uint8 = 0


@dataclass
class EndEffectorCommand(IdlStruct, typename="baxter_core_msgs::msg::dds_::EndEffectorCommand_"):
    id: uint32 = 0
    command: str = ""
    args: str = ""
    sender: str = ""
    sequence: uint32 = 0


@dataclass
class EndEffectorState(IdlStruct, typename="baxter_core_msgs::msg::dds_::EndEffectorState_"):
    timestamp: Time = field(default_factory=Time)
    id: uint32 = 65538
    enabled: uint8 = 1
    calibrated: uint8 = 0
    ready: uint8 = 1
    moving: uint8 = 0
    gripping: uint8 = 0
    missed: uint8 = 0
    error: uint8 = 0
    reverse: uint8 = 0
    position: float32 = 0.0
    force: float32 = 0.0
    state: str = "{}"
    command: str = ""
    command_sender: str = ""
    command_sequence: uint32 = 0


@dataclass
class Bool(IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool = False


@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    data: float64 = 0.0


@dataclass
class UInt16(IdlStruct, typename="std_msgs::msg::dds_::UInt16_"):
    data: uint16 = 0


@dataclass
class Image(IdlStruct, typename="sensor_msgs::msg::dds_::Image_"):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    encoding: str = ""
    is_bigendian: uint8 = 0
    step: uint32 = 0
    data: sequence[uint8] = field(default_factory=list)


@dataclass
class RegionOfInterest(IdlStruct, typename="sensor_msgs::msg::dds_::RegionOfInterest_"):
    x_offset: uint32 = 0
    y_offset: uint32 = 0
    height: uint32 = 0
    width: uint32 = 0
    do_rectify: bool = False


@dataclass
class CameraInfo(IdlStruct, typename="sensor_msgs::msg::dds_::CameraInfo_"):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    distortion_model: str = "plumb_bob"
    d: sequence[float64] = field(default_factory=list)
    k: array[float64, 9] = field(default_factory=lambda: [0.0] * 9)
    r: array[float64, 9] = field(default_factory=lambda: [0.0] * 9)
    p: array[float64, 12] = field(default_factory=lambda: [0.0] * 12)
    binning_x: uint32 = 0
    binning_y: uint32 = 0
    roi: RegionOfInterest = field(default_factory=RegionOfInterest)


# rclcpp's default: reliable, volatile, keep-last 10 (what ros1_bridge uses); the settings are
# latched in ROS 1, transient-local through the bridge.
QOS = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10),
          Policy.Durability.Volatile)
LATCHED = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1),
              Policy.Durability.TransientLocal)

SIDES = ("left", "right")
ARM_JOINTS = {s: [f"{s}_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")] for s in SIDES}
FINGERS = {"left": ["l_gripper_l_finger_joint", "l_gripper_r_finger_joint"],
           "right": ["r_gripper_l_finger_joint", "r_gripper_r_finger_joint"]}
# URDF velocity limits (rad/s) of s0, s1, e0, e1, w0, w1, w2.
VELOCITY = [1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0]


class Node:
    def __init__(self, domain):
        self.dp = DomainParticipant(domain)
        self.topics = {}

    def topic(self, name, ty, qos=QOS):
        if name not in self.topics:
            # ROS name /a/b -> DDS topic rt/a/b
            self.topics[name] = Topic(self.dp, "rt/" + name.lstrip("/"), ty, qos=qos)
        return self.topics[name]

    def reader(self, name, ty, qos=QOS):
        return DataReader(self.dp, self.topic(name, ty, qos), qos=qos)

    def writer(self, name, ty, qos=QOS):
        return DataWriter(self.dp, self.topic(name, ty, qos), qos=qos)


def take(reader, n):
    """Valid samples only (a writer leaving gives InvalidSample notifications)."""
    return [m for m in reader.take(N=n) if type(m).__name__ != "InvalidSample"]


def wait(pred, timeout, step=0.01):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(step)
    return pred()


def stamp_now():
    t = time.time()
    return Time(sec=int(t), nanosec=int((t % 1) * 1e9))


# ---------------------------------------------------------------- client of a robot
def client(args):
    n = Node(args.domain)
    js = n.reader("robot/joint_states", JointState)
    rs = n.reader("robot/state", AssemblyState)
    gs = n.reader("robot/end_effector/left_gripper/state", EndEffectorState)
    gc = n.writer("robot/end_effector/left_gripper/command", EndEffectorCommand)
    jc = n.writer("robot/limb/left/joint_command", JointCommand)
    ratio = n.writer("robot/limb/left/set_speed_ratio", Float64, LATCHED)
    enable = n.writer("robot/set_super_enable", Bool)
    # Camera drivers publish best effort; a reliable reader would never match them.
    sensor = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5),
                 Policy.Durability.Volatile)
    imgs = {t: n.reader(t, Image, sensor) for t in args.image_topic}
    seen = {"arm_messages": 0, "finger_messages": 0, "robot_state": None, "gripper": None,
            "joints": {}, "images": {}}
    lock = threading.Lock()
    stop = threading.Event()

    def pump():
        while not stop.is_set():
            with lock:
                for m in take(js, 100):
                    if set(ARM_JOINTS["left"]) <= set(m.name):
                        seen["arm_messages"] += 1
                        seen["joints"] = dict(zip(m.name, m.position))
                    elif set(m.name) <= set(FINGERS["left"] + FINGERS["right"]) and m.name:
                        seen["finger_messages"] += 1
                for m in take(rs, 100):
                    seen["robot_state"] = m
                for m in take(gs, 100):
                    seen["gripper"] = m
                for t, r in imgs.items():
                    for m in take(r, 10):
                        seen["images"][t] = m
            time.sleep(0.005)

    threading.Thread(target=pump, daemon=True).start()
    checks = {}

    def get(k):
        with lock:
            return seen[k]

    checks["joint_states"] = wait(lambda: get("arm_messages") > 10, 20)
    checks["finger_joint_states"] = wait(lambda: get("finger_messages") > 2, 10)
    checks["robot_state"] = wait(lambda: get("robot_state") is not None, 10)
    checks["gripper_state"] = wait(lambda: get("gripper") is not None, 10)
    ratio.write(Float64(data=1.0))
    if args.enable:
        def enabled():
            enable.write(Bool(data=True))  # re-sent until the state says so, as the SDK does
            s = get("robot_state")
            return s is not None and s.enabled
        checks["robot_enabled"] = wait(enabled, 10, step=0.1)

    def command(cmd, args_json, seq, done, timeout=10.0):
        m = EndEffectorCommand(id=65538, command=cmd, args=args_json,
                               sender=f"/cyclone_client_{cmd}", sequence=seq)
        end = time.monotonic() + timeout
        acked = False
        while time.monotonic() < end:
            g = get("gripper")
            acked = acked or (g is not None and g.command_sender == m.sender
                              and g.command_sequence in (m.sequence, 0))
            if acked and done(g):
                return True
            gc.write(m)  # the SDK re-publishes until the state says it is done
            time.sleep(0.05)
        return False

    checks["gripper_calibrated"] = command(
        "calibrate", "", 1, lambda g: g.calibrated == 1 and g.ready == 1)
    checks["gripper_closed"] = command(
        "go", json.dumps({"position": 0.0}), 2,
        lambda g: g.moving == 0 and (g.gripping == 1 or g.missed == 1 or g.position < 5.0))
    names = ARM_JOINTS["left"]
    start = [get("joints").get(j, 0.0) for j in names]
    target = list(start)
    target[0] = start[0] + 0.3
    t0 = time.monotonic()
    while time.monotonic() - t0 < 3.0:
        a = min(1.0, (time.monotonic() - t0) / 2.0)
        q = [s + a * (t - s) for s, t in zip(start, target)]
        jc.write(JointCommand(mode=1, command=q, names=names))
        time.sleep(0.01)
    moved = get("joints").get("left_s0", 0.0) - start[0]
    checks["arm_moved"] = abs(moved - 0.3) < 0.02
    for t in imgs:
        checks["image " + t] = wait(lambda: t in get("images"), 20)
    stop.set()
    ims = get("images")
    g = get("gripper")
    print(json.dumps({
        "role": "client",
        "checks": checks,
        "left_s0_moved": moved,
        "arm_messages": get("arm_messages"),
        "finger_messages": get("finger_messages"),
        "gripper": None if g is None else {
            "calibrated": g.calibrated, "gripping": g.gripping, "missed": g.missed,
            "position": g.position, "command": g.command, "sequence": g.command_sequence},
        "images": {t: {"width": im.width, "height": im.height, "encoding": im.encoding,
                       "bytes": len(im.data), "frame_id": im.header.frame_id}
                   for t, im in ims.items()},
    }), flush=True)
    return 0 if all(checks.values()) else 1


# ---------------------------------------------------------------- a robot for the driver
class Robot:
    def __init__(self, n):
        self.q = {s: [0.0] * 7 for s in SIDES}
        self.target = {s: [0.0] * 7 for s in SIDES}
        self.last_cmd = {s: 0.0 for s in SIDES}
        self.ratio = {s: 0.3 for s in SIDES}
        self.timeout = {s: 0.2 for s in SIDES}
        self.rate = 100
        self.enabled = False
        self.grippers = {s: EndEffectorState(position=0.0) for s in SIDES}
        self.handled = {s: [] for s in SIDES}
        self.settings = {"speed_ratio": {}, "command_timeout": {}, "joint_state_rate": None}
        self.commands = {s: 0 for s in SIDES}
        self.js = n.writer("robot/joint_states", JointState)
        self.fingers = n.writer("robot/joint_states", JointState)
        self.rs = n.writer("robot/state", AssemblyState)
        self.gs = {s: n.writer(f"robot/end_effector/{s}_gripper/state", EndEffectorState)
                   for s in SIDES}
        self.jc = {s: n.reader(f"robot/limb/{s}/joint_command", JointCommand) for s in SIDES}
        self.gc = {s: n.reader(f"robot/end_effector/{s}_gripper/command", EndEffectorCommand)
                   for s in SIDES}
        self.sr = {s: n.reader(f"robot/limb/{s}/set_speed_ratio", Float64, LATCHED)
                   for s in SIDES}
        self.ct = {s: n.reader(f"robot/limb/{s}/joint_command_timeout", Float64, LATCHED)
                   for s in SIDES}
        self.jr = n.reader("robot/joint_state_publish_rate", UInt16, LATCHED)
        self.en = n.reader("robot/set_super_enable", Bool)

    def receive(self, now):
        for m in take(self.en, 100):
            self.enabled = bool(m.data)
        for m in take(self.jr, 10):
            self.settings["joint_state_rate"] = m.data
        for s in SIDES:
            for m in take(self.sr[s], 10):
                self.settings["speed_ratio"][s] = m.data
                self.ratio[s] = min(1.0, max(0.0, m.data))
            for m in take(self.ct[s], 10):
                self.settings["command_timeout"][s] = m.data
                self.timeout[s] = m.data
            for m in take(self.jc[s], 1000):
                self.commands[s] += 1
                if self.enabled and m.mode == 1 and list(m.names) == ARM_JOINTS[s]:
                    self.target[s] = list(m.command)
                    self.last_cmd[s] = now
            for m in take(self.gc[s], 100):
                self.gripper_command(s, m)

    def gripper_command(self, s, m):
        g = self.grippers[s]
        if g.command_sender == m.sender and g.command_sequence == m.sequence:
            return  # a re-send of what was handled
        if m.command in ("go", "grip", "release") and g.calibrated != 1:
            return
        self.handled[s].append(m.command)
        g.command, g.command_sender, g.command_sequence = m.command, m.sender, m.sequence
        args = json.loads(m.args) if m.args.strip() else {}
        if m.command == "calibrate":
            g.calibrated, g.ready, g.position = 1, 1, 100.0
        elif m.command == "go":
            p = float(args.get("position", 100.0))
            if p < 30.0:
                g.position, g.gripping, g.missed = 30.0, 1, 0
            else:
                g.position, g.gripping, g.missed = p, 0, 0

    def step(self, now, dt, tick):
        for s in SIDES:
            fresh = now - self.last_cmd[s] <= self.timeout[s]
            if not (self.enabled and fresh):
                self.target[s] = list(self.q[s])
            for k in range(7):
                v = VELOCITY[k] * self.ratio[s] * dt
                self.q[s][k] += max(-v, min(v, self.target[s][k] - self.q[s][k]))
        header = Header(stamp=stamp_now())
        every = max(1, round(100 / max(1, self.rate)))
        if tick % every == 0:
            names = ARM_JOINTS["left"] + ARM_JOINTS["right"]
            q = self.q["left"] + self.q["right"]
            self.js.write(JointState(header=header, name=names, position=q,
                                     velocity=[0.0] * 14, effort=[0.0] * 14))
        if tick % 5 == 0:
            names = FINGERS["left"] + FINGERS["right"]
            self.fingers.write(JointState(header=header, name=names, position=[0.0] * 4,
                                          velocity=[0.0] * 4, effort=[0.0] * 4))
            self.rs.write(AssemblyState(ready=self.enabled, enabled=self.enabled))
            for s in SIDES:
                self.grippers[s].timestamp = stamp_now()
                self.gs[s].write(self.grippers[s])


def robot(args):
    n = Node(args.domain)
    r = Robot(n)
    closed = threading.Event()

    def watch_stdin():
        sys.stdin.read()
        closed.set()

    threading.Thread(target=watch_stdin, daemon=True).start()
    print(json.dumps({"role": "robot", "ready": True}), flush=True)
    tick, dt = 0, 0.01
    nxt = time.monotonic()
    end = time.monotonic() + args.duration
    while not closed.is_set() and time.monotonic() < end:
        now = time.monotonic()
        r.receive(now)
        r.step(now, dt, tick)
        tick += 1
        nxt += dt
        time.sleep(max(0.0, nxt - time.monotonic()))
    print(json.dumps({
        "role": "robot",
        "settings": r.settings,
        "commands": r.commands,
        "gripper_handled": r.handled,
        "q": r.q,
        "enabled": r.enabled,
    }), flush=True)
    return 0


# ---------------------------------------------------------------- a camera
def camera(args):
    """A Kinect-like camera: rgb8 colour (a gradient with a square that moves), 16UC1 depth
    registered to it (1 m, the square 0.8 m), CameraInfo; as a camera driver publishes them
    (sensor-data QoS: best effort). Runs until its stdin closes."""
    n = Node(args.domain)
    best_effort = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5),
                      Policy.Durability.Volatile)
    base = args.camera_ns.rstrip("/")
    color = n.writer(f"{base}/image_color_rect", Image, best_effort)
    depth = n.writer(f"{base}/image_depth_rect", Image, best_effort)
    info = n.writer(f"{base}/camera_info", CameraInfo, best_effort)
    w, h = (int(x) for x in args.size.split("x"))
    f = w / (2 * math.tan(math.radians(35)))
    k = [f, 0.0, (w - 1) / 2, 0.0, f, (h - 1) / 2, 0.0, 0.0, 1.0]
    closed = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), closed.set()), daemon=True).start()
    print(json.dumps({"role": "camera", "ready": True}), flush=True)
    frames = 0
    end = time.monotonic() + args.duration
    while not closed.is_set() and time.monotonic() < end:
        header = Header(stamp=stamp_now(), frame_id=args.frame)
        x0 = (frames * 4) % (w - 20)
        rgb = bytearray(w * h * 3)
        dep = bytearray(w * h * 2)
        for y in range(h):
            for x in range(w):
                i = y * w + x
                inside = x0 <= x < x0 + 20 and h // 2 - 10 <= y < h // 2 + 10
                rgb[3 * i:3 * i + 3] = bytes((255, 0, 0)) if inside else bytes((x * 255 // w, y * 255 // h, 128))
                mm = 800 if inside else 1000
                dep[2 * i:2 * i + 2] = mm.to_bytes(2, "little")
        color.write(Image(header=header, height=h, width=w, encoding="rgb8", step=w * 3,
                          data=list(rgb)))
        depth.write(Image(header=header, height=h, width=w, encoding="16UC1", step=w * 2,
                          data=list(dep)))
        info.write(CameraInfo(header=header, height=h, width=w, d=[0.0] * 5, k=k,
                              r=[1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
                              p=[f, 0.0, (w - 1) / 2, 0.0, 0.0, f, (h - 1) / 2, 0.0,
                                 0.0, 0.0, 1.0, 0.0]))
        frames += 1
        time.sleep(1.0 / args.rate)
    try:
        print(json.dumps({"role": "camera", "frames": frames}), flush=True)
    except BrokenPipeError:
        pass  # nobody reads the report
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("role", choices=["client", "robot", "camera"])
    p.add_argument("--domain", type=int, default=0)
    p.add_argument("--duration", type=float, default=60.0, help="robot: stop after this")
    p.add_argument("--image-topic", action="append", default=[],
                   help="client: also read this Image topic (repeatable)")
    p.add_argument("--enable", action="store_true", help="client: enable the robot first")
    p.add_argument("--camera-ns", default="/kinect2/qhd", help="camera: topic namespace")
    p.add_argument("--size", default="64x48", help="camera: WIDTHxHEIGHT")
    p.add_argument("--rate", type=float, default=15.0, help="camera: frames per second")
    p.add_argument("--frame", default="kinect2_rgb_optical_frame", help="camera: frame_id")
    a = p.parse_args()
    return {"client": client, "robot": robot, "camera": camera}[a.role](a)


if __name__ == "__main__":
    sys.exit(main())
