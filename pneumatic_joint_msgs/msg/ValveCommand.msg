# Commanded valve mass flows of every joint, in the joint order of the PlantState it answers; positive flows into the chamber.
std_msgs/Header header
uint64 step                # the PlantState step this command answers
uint64 source              # the sending controller's id (random per configure)
float64[] mass_flow_1      # chamber 1 mass flows, kg/s
float64[] mass_flow_2      # chamber 2 mass flows, kg/s
uint8[16] mac              # MAC of the stack's key over the message's other fields
                           # (pneumatic_joint_runtime.membership); always the last field
