# Supervisor parameters, Approach 2: dynamic safety zones with linear search of the stop time (paper 2.2.2).
#
# Only this approach's own keys; every other value is in ../supervisor_common.yaml (ssm-params merges them
# into ../linear_search.yaml, the complete file that `--params-file` takes).
supervisor:
  ros__parameters:
    approach: linear_search       # Approach 2 (linear search of t_s over stop_time.linear_set_s)
