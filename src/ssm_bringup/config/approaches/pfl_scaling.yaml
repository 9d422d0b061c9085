# Supervisor parameters, Approach 5: SSM with power and force limiting, ISO/TS 15066 Annex A (issue 23): Approach 4's
# override search with zones that allow a contact below the body region's permissible speed.
#
# Only this approach's own keys; every other value is in ../supervisor_common.yaml (ssm-params merges them
# into ../pfl_scaling.yaml, the complete file that `--params-file` takes).
supervisor:
  ros__parameters:
    approach: pfl_scaling         # Approach 5: Approach 4's search, zones cut below the permissible speed (group contact)
