# One sample of a running trial, streamed at the control rate; the arrays are in the robot's joint order.
std_msgs/Header header     # stamp: that of the plant state the sample was played with
uint64 source              # the sending controller's id (random per configure)
uint32 trial               # trial number j within the run, 1-based
uint32 k                   # sample index within the trial, 0..samples-1
string trajectory_id       # id (hash) of the trajectory being tracked
float64[] reference        # desired angles phi_d[k], rad
float64[] angle            # measured angles phi[k], rad
float64[] error            # e[k] = phi_d[k] - phi[k], rad
float64[] feedforward_torque  # tau_ILC[k] applied, N m
float64[] feedback_torque  # tau_PI[k]: PI and velocity terms, N m
uint8[16] mac              # MAC of the stack's key over the message's other fields
                           # (pneumatic_joint_runtime.membership); always the last field
