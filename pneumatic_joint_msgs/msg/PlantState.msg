# Measured state of every joint of the plant (a robot of one or more joints) at simulation
# step `step`, one message per step. The arrays are in the robot description's joint order, as in
# sensor_msgs/JointState.
uint8 TIMING_LOCKSTEP = 0  # the plant steps once per command and owns simulated time
uint8 TIMING_REALTIME = 1  # the plant steps on its 1 kHz wall-clock loop
std_msgs/Header header     # stamp: time of step k (sim time in lockstep); frame_id: the robot
uint64 source              # the sending plant's id (random per configure)
uint64 step                # step index k since the plant started (or was reset)
uint32 epoch               # incremented by each reset of the plant: a run in progress
                           # cannot go on across a reset (its controller aborts it)
uint64 controller          # the source of the controller whose commands the plant
                           # follows (0: none yet); another controller refuses to run
string[] name              # the joints, in the robot's order
float64[] angle            # joint angles phi, rad
float64[] velocity         # joint velocities dphi/dt, rad/s
float64[] pressure_1       # chamber 1 pressures p_1 (absolute), Pa
float64[] pressure_2       # chamber 2 pressures p_2 (absolute), Pa
uint32 command_age         # realtime: steps by which the command integrated into this state
                           # was older than the one due (0: on time; always 0 in lockstep)
uint8 timing_mode          # the plant's timing mode (TIMING_*)
uint8[16] mac              # MAC of the stack's key over the message's other fields
                           # (pneumatic_joint_runtime.membership); always the last field
