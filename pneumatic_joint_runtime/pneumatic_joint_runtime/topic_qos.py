"""QoS of the stack's topics: one definition for every node and client that uses them."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# The 1 kHz streams (/plant_state, /valve_command, /joint_states, /clock). A reliable writer
# keeps its last `depth` samples to re-send to a reader that lost some. Loop partners are never
# more than a sample behind, but a recorder on a loaded machine can be: with a depth of 10 a
# niced recorder's bag missed runs of 4-27 plant states, with 1000 (and a lockstep stack at
# 1.5 k steps/s) runs of ~90. 10,000 samples (~7-10 s, ~2 MB) of history cost nothing on the
# loop and let a lagging reader catch up.
STREAM_PUBLISHER_QOS = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
# The loops' own input: lockstep has one sample in flight at a time; in realtime the controller
# answers every state and the plant takes every command, in order (a stall longer than this
# depth loses the oldest: the controller then plays or skips the samples passed).
STREAM_SUBSCRIPTION_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# /trial_sample and /trial_result: every sample of a trial is learned from; 10 s of samples.
TRIAL_QOS = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
# /feedforward_table and /run_event: a late subscriber gets the latest one.
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Their receivers (the controller's tables, the ILC's run events): a queue of 100, so that a
# burst of other publishers' messages (a second ILC, a script) queued before the executor takes
# them cannot displace the one of the run; a late subscriber still gets the latest one.
LATCHED_SUBSCRIPTION_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
# The services and the action a user calls (run_trajectory, stop, forget_table, reset): every
# request is kept until it is answered (ROS's default keeps the last 10, so a burst of calls
# lost all but those). A client that keeps its own responses the same way gets every answer.
SERVICE_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
