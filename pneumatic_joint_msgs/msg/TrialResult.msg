string TABLE_NONE = "none"
string TABLE_MATCHED = "matched"
string TABLE_PREVIOUS = "previous"
# Summary of one finished (or aborted) trial; the arrays are in the robot's joint order. A
# trial starts and ends at the same step for every joint.
std_msgs/Header header     # stamp: the end of the trial (the controller's clock)
uint64 source              # the sending controller's id (random per configure)
uint32 trial               # trial number j within the run, 1-based
string trajectory_id       # the trajectory's id (of every joint's)
string[] name              # the joints
string[] joint_trajectory_id  # each joint's trial cycle id: the key of its learned table
bool learning              # the run feeds the ILC
uint32 samples             # samples streamed in this trial
uint32 expected_samples    # samples of the (common) trial cycle
bool complete              # all samples ran; false after an abort, a watchdog or a stop
string abort_reason        # empty when complete
float64[] e_max            # max |e| over the trial's samples of the trajectory, rad
float64[] e_rms            # RMS of e over the same samples, rad
uint32[] table_trial       # trial of the table applied; 0 = none
string[] table_source      # TABLE_*
float64[] start_angle_error  # phi_d[0] - phi[0], rad
float64[] start_velocity   # phi_dot[0], rad/s
uint32 foreign_messages    # messages without a valid MAC the controller ignored during
                           # the trial (since the previous result or the run's start)
uint8[16] mac              # MAC of the stack's key over the message's other fields
                           # (pneumatic_joint_runtime.membership); always the last field
