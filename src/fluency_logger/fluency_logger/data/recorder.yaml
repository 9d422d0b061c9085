# Parameters of the recorder node (fluency_logger.logger_params.RecorderParams): the defaults when no
# params file is given. A params file of your own must give every one (copy this file); -p on top.
recorder:
  ros__parameters:
    output: ""                   # "" = rosbag2_<date>-<time> in the working directory (ros2 bag record's name)
    topics: [""]                 # empty: every topic discovered (a params file writes an empty list as [""])
    exclude: ["/rosout", "/parameter_events"]  # ROS 2's own log and parameter-event topics: not the cell's data
    discovery_period_s: 0.5      # proposed: a new topic is subscribed within half a second
    qos_depth: 1000              # 1 s of /joint_states at 1 kHz, so a slow write loses nothing
    chunk_size_bytes: 1048576    # 1 MiB: the mcap library's default chunk size
    flush_period_s: 1.0          # proposed: at most this much is lost if the recorder is killed
    lag_warning_s: 0.5           # proposed: warn when a message waited this long to be written (half of qos_depth's 1 s)
    progress_period_s: 0.05      # one supervisor period (20 Hz, paper section 3.1): a lockstep robot waits at most this much
    progress_topic: /joint_states  # the densest topic, the robot's own: ~/progress is its newest stamp written (recorder_progress.py)
    fsync: false                 # proposed: no fsync per flush (it costs milliseconds on a loaded disk)
    executor: events             # rclpy's EventsExecutor (less overhead per message than the single-threaded one)
    approach: ""                 # run metadata: set by the cell (ssm-cell)
    participant: ""              # run metadata
    test: ""                     # run metadata
    seed: ""                     # run metadata
    software_version: ""         # "" = "fluency_logger <version>"
    parameters_file: ""          # "" = none stored
