# Output of the supervisory controller, one message per cycle (20 Hz) on /ssm/status.
# Every field is a plain number, string or array so it can be plotted in Foxglove directly.
std_msgs/Header header               # stamp = cycle time t0; frame_id = panda_link0

uint8 STATE_CLEAR = 0                # no stop needed: the robot may move
uint8 STATE_STOP = 1                 # a stop is engaged (published this cycle or earlier), not yet cleared
uint8 STATE_HOLD = 2                 # the check passes again; waiting for the hold time before clearing
uint8 STATE_FAULT = 3                # inputs missing, stale or invalid, or solver failure: stop with t_s,wc

string approach                      # "optimal", "linear_search", "static", "speed_scaling" or "pfl_scaling"
string solver                        # "exact" or "ipopt" for Approach 1, "" otherwise
uint8 state                          # one of STATE_*
string state_name                    # "clear", "stop", "hold" or "fault"
bool stop_requested                  # true in the cycle that published a stop trajectory
bool clear_to_resume                 # true when the robot may move (state == STATE_CLEAR)
uint32 stops_requested               # stop trajectories published since start

float64 stop_time_s                  # t_s of this cycle's candidate stop trajectory
float64 reaction_time_s              # t_r used by the zones (the stop starts at t0 + t_r)
string[] capsule_names               # robot capsules: base, upper_arm, forearm, hand
float64[] zone_radius_m              # r_sz = r_v + S_p per robot capsule, same order as capsule_names
float64[] separation_m               # S_p per robot capsule

uint32 people                        # skeletons with enough valid capsules this cycle
float64 min_distance_m               # smallest distance between a robot and a human segment (axes)
float64 min_clearance_m              # min over pairs of distance - r_v - r_h (gap between the capsules)
float64 min_zone_margin_m            # min over pairs of distance - r_sz - r_h - allowance; negative = violated
string closest_robot_capsule         # the pair of min_zone_margin_m
string closest_human_capsule
int32 closest_person_id
geometry_msgs/Point closest_point_robot
geometry_msgs/Point closest_point_human

float64 solve_time_ms                # stop-time strategy
float64 cycle_time_ms                # whole supervisory cycle (callback)
float64 skeleton_age_ms              # t0 - stamp of the skeleton used
float64 joint_state_age_ms           # t0 - stamp of the joint state used
float64 reaction_ms                  # skeleton stamp -> stop published (NaN when no stop this cycle)
bool reaction_budget_exceeded        # reaction_ms > t_r * 1000
string binding_limit                 # which limit fixes t_s, e.g. "torque joint 2"
string reason                        # why the state is what it is (human-readable)
float64 speed_override               # alpha commanded from t0 + t_r (Approach 4, issue 14; 1 = nominal rate)
# Approach 5 (pfl_scaling, issue 23: SSM with power and force limiting, ISO/TS 15066 Annex A), of the closest pair:
string closest_body_region           # the governing body region of closest_human_capsule ("" for Approaches 1-4)
float64 closest_permissible_speed_m_s  # its v_perm [m/s]; 0: no contact while the robot moves (Approaches 1-4, the head)
float64 closest_robot_speed_m_s      # end-point speed of closest_robot_capsule at the joint state [m/s] (NaN: not computed)
