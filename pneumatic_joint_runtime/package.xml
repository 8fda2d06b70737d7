<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pneumatic_joint_runtime</name>
  <version>0.1.0</version>
  <description>ROS 2 plumbing shared by the stack's nodes: the realtime and message loops, realtime scheduling, topic QoS, parameters declared from schema files and the node main (signals, exit codes).</description>
  <maintainer email="dev@pneumatic-joint.invalid">Pneumatic joint developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>pneumatic_joint_description</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>pneumatic_joint_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
