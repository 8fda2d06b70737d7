<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pneumatic_joint_sim</name>
  <version>0.1.0</version>
  <description>Simulated pneumatic swivel joint (paper eq. 2 plus friction, dead volumes, valve and sensor noise) and its ROS 2 plant node.</description>
  <maintainer email="dev@pneumatic-joint.invalid">Pneumatic joint developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>pneumatic_joint_msgs</exec_depend>
  <exec_depend>pneumatic_joint_description</exec_depend>
  <exec_depend>pneumatic_joint_runtime</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
