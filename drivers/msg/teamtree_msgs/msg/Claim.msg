# A robot's bid for a behavior. seq is the sequence number of the first PeerState that carried it.
uint32 node
float64 potential
uint64 seq
