# Supervisor parameters, Approach 3: static safety zones (paper section 2.2.3).
#
# Only this approach's own keys; every other value is in ../supervisor_common.yaml (ssm-params merges them
# into ../static.yaml, the complete file that `--params-file` takes).
supervisor:
  ros__parameters:
    approach: static              # Approach 3 (t_s = stop_time.t_s_wc_s, v_r = zones.v_r_m_s)
