<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS default profile of every process of the project (tools/ros_env.sh exports it as
  FASTRTPS_DEFAULT_PROFILES_FILE): UDPv4 on the loopback interface only, no shared memory.

  Why not shared memory: before sending to a participant for the first time, Fast DDS opens
  its shared-memory port and checks the port's health; when that check does not pass at once
  (the listener's process slow to tick on a loaded 2-core VM, or a port left behind by a killed
  process), the sender sleeps healthy_check_timeout / 3 = 333 ms (up to 1 s in all) while it
  holds the participant's send lock, so every publish of that process waits: the realtime plant
  stopped publishing for 0.1-1 s and the controller's watchdog aborted about one run in four in
  its approach (seen with gdb: the plant's loop in rcl_publish behind the event thread in
  SharedMemGlobal::open_port_internal). Over loopback UDP none of that exists.

  Why not ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: with it, rmw_fastrtps installs transports of
  its own (shared memory, and UDP sockets bound to every interface) and ignores this profile.
  tools/ros_env.sh therefore sets the range to SUBNET, which leaves the transports to this
  profile; with the interface allow-list below every socket is bound to 127.0.0.1 (the
  multicast discovery socket to its group on the loopback interface), so nothing is sent to or
  received from another host (tests/integration/test_isolation.py checks a node's sockets).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="pneumatic_joint_loopback" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
