# One event of a teamtree run, as its progress line says it: who took what, collisions,
# faults, dialogue lines. Faults and collisions are here even when no dialogue follows them.

string KIND_PROGRESS=progress
string KIND_COLLISION=collision
string KIND_FAULT=fault
string KIND_DIALOGUE=dialogue

builtin_interfaces/Time stamp
# The agent the event is about.
string agent
# KIND_PROGRESS, KIND_COLLISION, KIND_FAULT or KIND_DIALOGUE.
string kind
string text
