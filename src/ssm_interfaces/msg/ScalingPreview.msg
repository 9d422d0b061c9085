# What the executor plans when it follows a speed override (Approach 4, issue 14), on /panda/scaling_preview:
# its planned path-time rate (pending overrides applied) and the nominal path q_n(s) ahead, sampled in path
# time. The supervisor's speed_scaling predicts each candidate override on it (candidate_window.PathPreview).
# Published by the simulated robot when the preview changes and at least once per supervisor period.
std_msgs/Header header               # stamp = the robot's time of the preview (a tick time)
bool running                         # false: no preview (the task is not running); the fields below are unset
builtin_interfaces/Time status_stamp # stamp (cycle t0) of the newest /ssm/status whose override (and stops) the preview includes
AlphaTransition schedule             # the planned rate from at most header.stamp on
bool has_previous                    # the rate before schedule.t_start_s (a pending override) is previous
AlphaTransition previous             # one level; used for t < schedule.t_start_s when has_previous
bool path_ends                       # the last sample is the end of the task: beyond it the path rests there
float64[] s                          # path times of the samples [s], increasing (the task's knots: exact quintic Hermite)
float64[] q                          # q_n(s) [rad], len(s) x 7 row-major, panda_joint1..7
float64[] dq_ds                      # dq_n/ds [rad/s], len(s) x 7 row-major
float64[] d2q_ds2                    # d2q_n/ds2 [rad/s^2], len(s) x 7 row-major
