# A SKILL node and the index of the child chosen for it.
uint32 node
uint32 child
