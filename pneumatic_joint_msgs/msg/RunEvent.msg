# A run of the controller started or ended. The ILC answers "started" (with learning on) with
# the table for trial 1: the persisted one of this trajectory, or zeros.
std_msgs/Header header
string event               # "started", "finished", "stopped" or "aborted"
string trajectory_id
uint32 repetitions         # trials requested
uint32 samples             # samples per trial
float64 sample_period      # s
bool learning              # the run feeds the ILC and applies its tables
string message             # human-readable detail (reason of a stop or abort)
