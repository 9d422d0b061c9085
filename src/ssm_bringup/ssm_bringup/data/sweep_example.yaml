# Example grid of ssm-sweep (ssm_bringup.sweep): how Approaches 1 and 2 trade fluency for clearance when the
# assumed human speed and the reaction time change. 2 approaches x 3 v_h x 2 t_r x 2 participants = 24 runs.
#   ssm-sweep src/ssm_bringup/ssm_bringup/data/sweep_example.yaml --out build/sweep/example
# Names: run fields (test, approach, participant, seed, task, path, path_file, mode, camera, max_time_s,
# cohort_seed) or supervisor parameters (ssm_supervisor.params.parameter_specs(); docs/parameters.md).

design: grid            # grid: every combination below; random: `samples` draws seeded by `seed`
# samples: 50           # random design only
# seed: 0               # random design only; a swept name then also takes {uniform: [low, high]} or
#                       # {integers: [low, high]}

fixed:                  # the same for every run
  test: A               # data/study.yaml's Test A: task test_A (Table III), path test_A (Fig. 4a)
  max_time_s: 120.0     # a run not finished by then is reported completed: false
  seed: 0               # camera noise and where the walker starts on its path

sweep:
  approach: [optimal, linear_search]          # Approaches 1 and 2 (paper section 2.2)
  zones.v_h_m_s: [1.2, 1.6, 2.0]              # 1.6: ISO/TS 15066 and ISO 13855 (paper section 2.1)
  timing.reaction_time_s: [0.05, 0.1]         # 0.05: the lab code's t_r (docs/parameters.md)
  participant: [0, 1]                         # of the 27-person cohort (data/study.yaml cohort_seed)
