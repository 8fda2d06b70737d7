# Learned feedforward torques tau_ILC of every joint for one trial of one trajectory. Published reliable + transient local.
std_msgs/Header header     # stamp: when the ILC computed it (the ILC's clock)
string trajectory_id       # the trajectory the tables apply to
uint32 trial               # the trial they are computed for (j+1)
float64 sample_period      # s
string law                 # learning law that produced them
string[] name              # the joints, in the robot's order
uint32[] delay             # ILC delay v per joint, samples
float64[] convergence_bound  # per joint: sup_w |Q (1 - L G e^{jwv})| on its model
uint32 samples             # N: samples per joint's table
float64[] torque           # tau_ILC, N m, row-major: joint i's sample k at i * samples + k
uint8[16] mac              # MAC of the stack's key over the message's other fields
                           # (pneumatic_joint_runtime.membership); always the last field
