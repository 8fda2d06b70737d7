# A chunk of consecutive samples of a running trial: k = k_first .. k_first + count - 1. The
# controller publishes one every sample_chunk control steps, and the last (partial) chunk of a
# trial, which it ends or cuts, before that trial's TrialResult. The per-joint arrays hold
# count × joints values, sample-major (row-major): sample i of joint j (the robot's joint
# order) at [i * joints + j], i.e. [s0 j0, s0 j1, ..., s1 j0, ...].
std_msgs/Header header     # stamp: that of the plant state the chunk's last sample was played with
uint64 source              # the sending controller's id (random per configure)
uint32 trial               # trial number j within the run, 1-based
uint32 k_first             # index of the chunk's first sample within the trial, 0..samples-1
uint32 count               # samples in the chunk, >= 1
string trajectory_id       # id (hash) of the trajectory being tracked
float64[] reference        # desired angles phi_d[k], rad
float64[] angle            # measured angles phi[k], rad
float64[] error            # e[k] = phi_d[k] - phi[k], rad
float64[] feedforward_torque  # tau_ILC[k] applied, N m
float64[] feedback_torque  # tau_PI[k]: PI and velocity terms, N m
uint8[16] mac              # MAC of the stack's key over the message's other fields
                           # (pneumatic_joint_runtime.membership); always the last field
