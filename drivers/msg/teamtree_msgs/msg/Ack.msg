# The highest sequence number one agent has received from a peer.
string agent
uint64 seq
