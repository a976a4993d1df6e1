# What the intent system (seed 4.1.2) believes about one object for one watched person, published
# every time it changes. Chance and SimScore follow the seed's definitions (eq. 4.1); Started and
# Done drive the robot's model of the person's tree.

# Observer clock (simulated or wall), when the belief was formed.
builtin_interfaces/Time stamp
# The agent that watches (a robot's name).
string observer
# The watched person.
string person
# The object, as named in the task tree.
string object
# Cosine similarity of the initial and the current hand-to-object direction (eq. 4.1), -1..1.
float64 sim_score
# Times this object had the highest SimScore during the current reach.
uint32 chance
# The person is taken to be going for this object.
bool started
# The object reached its target.
bool done
