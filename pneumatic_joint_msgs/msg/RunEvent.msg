# A run of the controller started or ended. The ILC answers "started" (with learning on) with
# the table for trial 1: the persisted one of this trajectory, or zeros.
string STARTED = "started"
string FINISHED = "finished"
string STOPPED = "stopped"
string ABORTED = "aborted"

std_msgs/Header header
uint64 source              # the sending controller's id (random per configure)
string event               # STARTED, FINISHED, STOPPED or ABORTED
string trajectory_id
uint32 repetitions         # trials requested
uint32 samples             # samples per trial (the trial cycle)
uint32 tracked_samples     # its first samples that are the requested trajectory (the rest of
                           # the cycle returns to the start): a trial's e_max and e_rms cover these
float64 sample_period      # s
bool learning              # the run feeds the ILC and applies its tables
string message             # human-readable detail (reason of a stop or abort)
# The gains the controller runs the run with (pneumatic_joint_control ControllerGains, SI), one
# value per joint, in the robot's order: the ILC models the loop it learns with these.
float64[] kp               # N m/rad
float64[] ki               # N m/(rad s)
float64[] kd               # N m s/rad
float64[] pressure_gain    # 1/s
float64[] torque_limit     # N m; 0: automatic
float64[] pressure_margin  # Pa
float64[] integral_deadband  # rad
uint8[16] mac              # MAC of the stack's key over the message's other fields
                           # (pneumatic_joint_runtime.membership); always the last field
