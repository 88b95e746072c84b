# The fused method's local planner (terrain_local_planner), once per processed cloud.
std_msgs/Header header      # stamp: the cloud's (the simulator's lock-step waits for it); frame: the map's (odom)

uint8 OK = 0                # a local path is published and followed
uint8 NO_PATH = 1           # no path to the exit this cycle: stopped, replanning
uint8 BACKING_OUT = 2       # no path for a while: reversing along the driven track, then replanning
uint8 BLOCKED = 3           # no path for longer than ~blocked_after_s: stopped, reported, not wandering
uint8 NO_MOTION = 4         # no odometry TF: the map cannot place clouds in odom (e.g. a bag with static TF)
uint8 WAITING = 5           # no global path yet (or it does not reach the map): nothing to plan to
uint8 NO_ROUTE = 6          # terminal: the global planner has no route round what was seen (or there is no global
                            # planner to ask): stopped until a new global path (goal); reason says why
uint8 state
string state_name

float32 speed_limit         # upper bound on the forward speed (m/s): stop within the observed free distance, slower on slopes
float32 free_distance       # observed, traversable distance ahead along the local path (m)
float32 slope               # steepest local-plane slope on the path ahead (rad)
float32 path_length         # length of local_path (m)
float32 path_cost           # A* cost of local_path plus the global path's remaining cost from its exit (m-equivalent)
int32 lethal_cells          # lethal cells in the local map (count)
int32 unknown_cells         # unobserved cells in the local map (count)
float32 map_update_ms       # time of the terrain map update for this cloud (ms)
float32 traversability_ms   # time of the traversability pass (ms)
float32 plan_ms             # time of the local A* (ms)
string reason               # why not OK, or why slower than the path allows (OK), in words
