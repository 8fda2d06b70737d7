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
  multicast discovery socket to its group, joined on the loopback interface), and nothing is
  sent to another host (pneumatic_joint_bringup/test/integration/test_isolation.py checks a node's sockets). One
  caveat: Linux may deliver to that discovery socket the group's datagrams from another
  interface if some other socket of this host has joined the group there; discovery is not
  authenticated (SROS2, see the README, is what authenticates).
-->
<!--
  UDP's cost: a datagram that finds its socket's receive buffer full is dropped. With the
  default buffer (212,992 bytes, about 200 small datagrams: 0.2 s of the 1 kHz streams) a
  process that the host starved for a moment lost some (1,728 in one run of test_restarts.py,
  the kernel's RcvbufErrors), and a reliable writer repairs a loss only at its next heartbeat
  (3 s by default): a trial result lost that way reached neither the recorder nor the test in
  time. Hence receive buffers of 4 MiB (the kernel caps them at net.core.rmem_max, 4 MiB here;
  the same run then lost none) and a heartbeat every 100 ms while samples are unacknowledged.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_loopback</transport_id>
      <type>UDPv4</type>
      <receiveBufferSize>4194304</receiveBufferSize>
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
  <data_writer profile_name="pneumatic_joint_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
