# One tracked person: body keypoints in the frame of header.frame_id (panda_link0 for the cell).
# Keypoint order and names follow the 18-joint COCO layout (ssm_supervisor.keypoints).
std_msgs/Header header
int32 person_id                      # stable id of the tracked person (0, 1, ...)
string[] keypoint_names              # one name per keypoint, e.g. "neck", "left_wrist"
geometry_msgs/Point[] keypoints      # positions [m]; meaningless where confidence is 0
float32[] confidence                 # 0..1 per keypoint; 0 = missing or invalid (depth hole, off image)
float32[] position_uncertainty_m     # bound [m] on each keypoint's position error (p99 of the tracker's measured
                                     # error for its situation, human_tracker README); empty = unknown (old
                                     # bags: the supervisor uses its global Z_d); NaN or < 0 = missing keypoint
string[] cameras                     # names of the cameras this skeleton used (empty = not reported)
