<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pneumatic_joint_bringup</name>
  <version>0.1.0</version>
  <description>Runs of the pneumatic joint stack: the experiment command (offline, lockstep, realtime), the suite, the convergence report, the demo, the live view in Foxglove; the per-joint configuration and the middleware profile.</description>
  <maintainer email="dev@pneumatic-joint.invalid">Pneumatic joint developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>domain_coordinator</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>pneumatic_joint_msgs</exec_depend>
  <exec_depend>pneumatic_joint_description</exec_depend>
  <exec_depend>pneumatic_joint_runtime</exec_depend>
  <exec_depend>pneumatic_joint_sim</exec_depend>
  <exec_depend>pneumatic_joint_control</exec_depend>
  <exec_depend>pneumatic_joint_ilc</exec_depend>
  <exec_depend>pneumatic_joint_recorder</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>lifecycle_msgs</test_depend>
  <test_depend>action_msgs</test_depend>
  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>rcl_interfaces</test_depend>
  <test_depend>python3-mcap</test_depend>
  <test_depend>python3-websockets</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
