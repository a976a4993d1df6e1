# One turn of a dialogue between a robot and a person: the collision dialogue (seed 4.3), the
# fault dialogues (seed 3.3) and the request dialogue (seed chapter 7). The last turn of a
# dialogue carries its resolution.

string TOPIC_COLLISION=collision
string TOPIC_FAULT=fault
string TOPIC_REQUEST=request

builtin_interfaces/Time stamp
# TOPIC_COLLISION, TOPIC_FAULT or TOPIC_REQUEST.
string topic
# Who spoke (an agent's name).
string speaker
# What was said.
string text
# The object the dialogue is about ("" for a request).
string object
# "" while the dialogue goes on; its outcome on the last turn (robot-continues,
# human-continues, human_finish, robot_finish, collab_finish, robot_retry, or the chosen skill).
string resolution
