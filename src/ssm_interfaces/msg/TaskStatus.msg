# State of the simulated robot's task executor, on /panda/task_status (50 Hz).
std_msgs/Header header

uint8 STATE_RUNNING = 0
uint8 STATE_STOPPING = 1
uint8 STATE_STOPPED = 2
uint8 STATE_RESUMING = 3
uint8 STATE_DONE = 4
uint8 STATE_ERROR = 5

string task_name                     # e.g. "test_A"
uint8 state                          # one of STATE_*
string state_name                    # "running", "stopping", "stopped", "resuming", "done", "error"
float64 progress                     # 0..1 along the nominal task
float64 nominal_time_s               # position on the nominal timeline [s] (0 .. nominal duration)
float64 elapsed_s                    # time since the task started [s]
uint32 stops                         # stop trajectories engaged (supervisor and watchdog)
uint32 watchdog_stops                # of which started by the executor's own watchdog
uint32 late_stops                    # stops that arrived after their start time (reaction-time violations)
float64 tracking_error_rad           # max |q_commanded - q_measured| over joints, last period
bool done
string error                         # reason of the error state ("velocity limit joint 3: ..."), else ""
float64 speed_override               # path-time rate alpha commanded now (issue 14; 1 = nominal rate)
string override_note                 # why the latest override was clamped (NaN -> 0: stop; outside [0, 1]), else ""
