# The executor's path-time rate alpha(t) = ds/dt (ssm_supervisor.time_scaling.AlphaTransition, issue 14):
# from t_start_s the quintic sum_k coeffs[k] (t - t_start_s)^k for duration_s, then the constant target.
float64 t_start_s                    # start time [s] on the clock of the enclosing header (ROS time, not task time)
float64 s_start_s                    # path (nominal) time s at t_start_s [s]
float64[6] coeffs                    # alpha's polynomial in (t - t_start_s), ascending powers
float64 duration_s                   # length of the transition [s] (0: alpha constant = target)
float64 target                       # alpha after the transition, in [0, 1]
