# Run: python3 -m venv /tmp/rb && /tmp/rb/bin/pip install rosbags==0.11.9 && /tmp/rb/bin/python drivers/tools/rosbags_crosscheck.py
# Cross-check of the golden CDR bytes in drivers/tests/cdr_golden.rs with rosbags 0.11.9 (pip).
import pathlib
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
ts = get_typestore(Stores.ROS2_JAZZY)
root = pathlib.Path(__file__).resolve().parent.parent / 'msg'
add = {}
for pkg in ['teamtree_msgs', 'baxter_core_msgs']:
    for f in sorted((root / pkg / 'msg').glob('*.msg')):
        add.update(get_types_from_msg(f.read_text(), f'{pkg}/msg/{f.stem}'))
ts.register(add)
T = ts.types
Time = T['builtin_interfaces/msg/Time']; Header = T['std_msgs/msg/Header']
import numpy as np
def show(name, b): print(name, len(b) - 4, b.hex())
show('Time', bytes(ts.serialize_cdr(Time(sec=1700000000, nanosec=500), 'builtin_interfaces/msg/Time')))
js = T['sensor_msgs/msg/JointState'](header=Header(stamp=Time(sec=1, nanosec=2), frame_id='base'), name=['a', 'bc'], position=np.array([1.5]), velocity=np.array([], dtype=np.float64), effort=np.array([-2.0]))
show('JointState', bytes(ts.serialize_cdr(js, 'sensor_msgs/msg/JointState')))
jc = T['baxter_core_msgs/msg/JointCommand'](mode=1, command=np.array([0.5, -0.25]), names=['left_s0', 'left_s1'])
show('JointCommand', bytes(ts.serialize_cdr(jc, 'baxter_core_msgs/msg/JointCommand')))
ps = T['teamtree_msgs/msg/PeerState'](from_='r1', kind=0, tree_hash=0x0102030405060708, seq=3, stamp=1000,
    seen=[T['teamtree_msgs/msg/Ack'](agent='r2', seq=5)],
    claim=[T['teamtree_msgs/msg/Claim'](node=4, potential=0.5, seq=3)],
    working=np.array([], dtype=np.uint32), done=np.array([5], dtype=np.uint64),
    skills=[T['teamtree_msgs/msg/SkillChoice'](node=1, child=2)])
show('PeerState', bytes(ts.serialize_cdr(ps, 'teamtree_msgs/msg/PeerState')))
