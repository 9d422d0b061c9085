# Supervisor parameters, Approach 1: optimal scaling of dynamic safety zones (paper section 2.2.1).
#
# Only this approach's own keys; every other value is in ../supervisor_common.yaml (ssm-params merges them
# into ../optimal.yaml, the complete file that `--params-file` takes).
supervisor:
  ros__parameters:
    approach: optimal             # Approach 1 (optimal) | linear_search (2) | static (3) | speed_scaling (4) | pfl_scaling (5)
