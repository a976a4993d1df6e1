# The newest message one agent has received from a peer: the peer's name, its seq, and which
# start of the peer's process (incarnation) sent it.
string agent
uint64 seq
uint64 incarnation
