# The supervisor on the UR10 (issue 25): only what differs from supervisor_common.yaml (the Panda's).
#
# ssm-params merges supervisor_common.yaml, this file and an approach file into config/ur10/<approach>.yaml.
# The stop-time numbers follow one rule (docs/robots.md "UR10"): t_s,wc is the longest optimal stop along the
# robot's own tasks (bench/stop_times.py, every 10 ms of Tests A and B at full speed, 0.8 x its limits),
# rounded up to 0.05 s. For the UR10 that is 0.79 s -> 0.80 s. (The same rule gives the Panda 0.505 s ->
# 0.55 s; the Panda keeps the paper's 0.40 s, Table V, for the reproduction.)
supervisor:
  ros__parameters:
    robot: ur10                   # ssm_supervisor/data/robots/ur10 (docs/robots.md "UR10")
    stop_time:
      t_s_max_s: 0.80             # Approach 1's upper bound = t_s,wc, as the paper's 0.40 = 0.40 (header)
      t_s_wc_s: 0.80              # the longest optimal stop along the UR10's tasks, 0.79 s, rounded up (header)
      linear_set_s: [0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.45, 0.50, 0.55, 0.60, 0.65, 0.70, 0.75, 0.80]  # Approach 2: the Panda's 0.05 s steps up to t_s,wc
