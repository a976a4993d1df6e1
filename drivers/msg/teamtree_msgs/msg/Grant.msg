# What one voter grants: holder (in its process start incarnation) may work on node. A voter
# grants at most one of any set of conflicting claims at a time (planner/runtime/PROTOCOL.md).
string holder
uint64 incarnation
uint32 node
# The claim granted (the seq of the PeerState that first carried it), or 0 for work under way.
uint64 seq
