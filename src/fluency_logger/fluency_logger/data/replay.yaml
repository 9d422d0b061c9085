# Parameters of the replay node (fluency_logger.logger_params.ReplayParams): the defaults when no params
# file is given (then only bag is needed: -p bag:=<folder>). A params file of your own must give every one.
replay:
  ros__parameters:
    bag: ""                      # required: no default bag
    rate: 1.0                    # real time, as recorded
    topics: [""]                 # empty: every topic of the bag
    remap: [""]                  # none
    publish_clock: false         # the live cell's clock, not the recorded one
    clock_rate_hz: 100.0         # proposed: /clock every 10 ms
    restamp: auto                # all (a live cell rejects stale stamps), none with publish_clock or follow_clock
    loop: false                  # play once
    start_delay_s: 0.5           # proposed: for subscribers to match before the first message
    wait_subscribers: 0          # no wait for subscribers
    wait_timeout_s: 10.0         # proposed: longest wait for wait_subscribers, and at the end for the acknowledgements
    qos_depth: 100               # proposed: 0.1 s of /joint_states at 1 kHz
    follow_clock: false          # wall-clock playback
