# How long the sending robot expects one behavior to take it: its planned motion and the
# gripper's waits, from where its arm stands. Teammates choosing by expected finish times
# (teamtree_runtime's time-aware allocation) weigh it instead of their own durations.

# The behavior (node id, pre-order index in the tree).
uint32 node
# Seconds (finite, not negative).
float64 seconds
