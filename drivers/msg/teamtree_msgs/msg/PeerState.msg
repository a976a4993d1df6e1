# The whole state one teamtree agent publishes about itself, every time it changes and on every
# heartbeat (mirrors teamtree_runtime::PeerMessage). Peers keep only the newest by
# (incarnation, seq); the done set only grows, so lost, repeated or reordered messages are
# harmless.

uint8 KIND_ROBOT=0
uint8 KIND_HUMAN=1
uint8 KIND_WITNESS=2

# The agent's name, unique in the team ("robot1").
string from
# KIND_ROBOT, KIND_HUMAN or KIND_WITNESS (a voter without an arm).
uint8 kind
# FNV-1a of the tree's canonical notation: messages about another tree are refused.
uint64 tree_hash
# Sequence number of this message (grows by one per message, from 1 at each process start).
uint64 seq
# Sender's clock, nanoseconds since the sender started.
uint64 stamp
# The newest message received from each peer: the acknowledgement of their claims.
teamtree_msgs/Ack[] seen
# The behavior this agent bids for, if any.
teamtree_msgs/Claim[<=1] claim
# The behavior (node id, pre-order index in the tree) this agent works on, if any.
uint32[<=1] working
# Done behaviors as a bit set over the tree's behavior list (bit i of word i/64 = behavior i).
uint64[] done
# SKILL choices the sender knows.
teamtree_msgs/SkillChoice[] skills
# Which start of the sender's process this is: grows with every restart under the same name.
uint64 incarnation
# The claims the sender grants as a voter (robots and witnesses; people grant nothing).
teamtree_msgs/Grant[] grants
# What this robot expects each behavior it can do to take it (its plan); a behavior missing
# from a non-empty plan is one it cannot do. Empty: nothing told (people, witnesses, a robot
# choosing by the seed's rule).
teamtree_msgs/PlannedDuration[] plan
