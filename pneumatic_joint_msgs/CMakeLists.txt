cmake_minimum_required(VERSION 3.8)
project(pneumatic_joint_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/PlantState.msg"
  "msg/ValveCommand.msg"
  "msg/TrialSample.msg"
  "msg/TrialResult.msg"
  "msg/FeedforwardTable.msg"
  "msg/LoopTiming.msg"
  "msg/RunEvent.msg"
  "srv/RunTrajectory.srv"
  "srv/ForgetTable.srv"
  "action/RunTrajectory.action"
  DEPENDENCIES std_msgs trajectory_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
