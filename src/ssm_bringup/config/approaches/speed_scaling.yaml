# Supervisor parameters, Approach 4: speed scaling, slow down instead of stopping (issue 14; paper section 5).
#
# Only this approach's own keys; every other value is in ../supervisor_common.yaml (ssm-params merges them
# into ../speed_scaling.yaml, the complete file that `--params-file` takes).
supervisor:
  ros__parameters:
    approach: speed_scaling       # Approach 4: Approach 1's check, the override alpha (group speed_scaling)
