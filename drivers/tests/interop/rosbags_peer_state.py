"""PeerState golden bytes for drivers/tests/cdr_golden.rs, from an independent CDR encoder.

pip install --target /tmp/rosbags_pkg rosbags   (0.11.x; no ROS needed)
python3 drivers/tests/interop/rosbags_peer_state.py   (from the repository root)
"""
import sys
sys.path.insert(0, '/tmp/rosbags_pkg')
from pathlib import Path
from rosbags.typesys import get_typestore, Stores, get_types_from_msg
ts = get_typestore(Stores.ROS2_JAZZY)
base = Path('drivers/msg/teamtree_msgs/msg')
add = {}
for n in ['Ack', 'Claim', 'SkillChoice', 'Grant', 'PlannedDuration', 'PeerState']:
    add.update(get_types_from_msg((base / f'{n}.msg').read_text(), f'teamtree_msgs/msg/{n}'))
ts.register(add)
import numpy as np
Ack = ts.types['teamtree_msgs/msg/Ack']
Claim = ts.types['teamtree_msgs/msg/Claim']
Skill = ts.types['teamtree_msgs/msg/SkillChoice']
Grant = ts.types['teamtree_msgs/msg/Grant']
Planned = ts.types['teamtree_msgs/msg/PlannedDuration']
PS = ts.types['teamtree_msgs/msg/PeerState']
m = PS(from_='r1', kind=0, tree_hash=0x0102030405060708, seq=3, stamp=1000,
       seen=[Ack(agent='r2', seq=5, incarnation=2)],
       claim=[Claim(node=4, potential=0.5, seq=3)],
       working=np.array([], dtype=np.uint32),
       done=np.array([0b101], dtype=np.uint64),
       skills=[Skill(node=1, child=2)],
       incarnation=2,
       grants=[Grant(holder='r1', incarnation=2, node=4, seq=3)],
       plan=[Planned(node=4, seconds=7.5)])
print(ts.serialize_cdr(m, 'teamtree_msgs/msg/PeerState').tobytes().hex())
