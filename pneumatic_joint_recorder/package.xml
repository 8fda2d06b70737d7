<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pneumatic_joint_recorder</name>
  <version>0.1.0</version>
  <description>rosbag2-compatible MCAP recorder of the stack's topics and its bag writer.</description>
  <maintainer email="dev@pneumatic-joint.invalid">Pneumatic joint developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>pneumatic_joint_runtime</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>pneumatic_joint_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
