# Something that happened in the simulation. stamp = sim time; position = base_link in map (m).
# (String constants take the rest of their line as the value, so their comments are above them.)
# HAZARD_ENTERED / HAZARD_EXITED: the vehicle footprint entered / left a ground-truth hazard region.
# TIPPED_OVER: body z more than ~tip_over_deg from vertical. STUCK: commanded to move, no progress for
# ~stuck_time_s. GOAL_REACHED: base_link within ~goal_tolerance_m of the goal. RESET: a (re)start.
# COLLISION: the vehicle's footprint (or its Bullet body) started to touch a moving body (sim/movers);
# detail "mover I NAME" (I = the marker id on sim/movers).
string HAZARD_ENTERED=HAZARD_ENTERED
string HAZARD_EXITED=HAZARD_EXITED
string TIPPED_OVER=TIPPED_OVER
string STUCK=STUCK
string GOAL_REACHED=GOAL_REACHED
string RESET=RESET
string COLLISION=COLLISION

std_msgs/Header header
# one of the constants above
string type
# human-readable detail, e.g. "hazard 3" (the label of the hazard region, 8-connected, row-major order)
string detail
geometry_msgs/Point position
