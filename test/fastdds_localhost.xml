<?xml version="1.0" encoding="UTF-8"?>
<!--
  Copyright 2026 mobile_robot_control contributors
  SPDX-License-Identifier: Apache-2.0

  The middleware of the tests (test/conftest.py points FASTRTPS_DEFAULT_PROFILES_FILE here and
  sets ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT, which leaves the participant to this
  profile; with LOCALHOST rmw_fastrtps replaces the transports by its own, shared memory among
  them). Every participant of a test run, in the test process and in the node processes it
  starts, gets:
  - one UDPv4 transport, on the loopback interface only: its sockets are bound to 127.0.0.1,
    so that nothing off this machine reaches it (LOCALHOST's own UDP sockets are bound to
    0.0.0.0);
  - no shared-memory transport: a process killed while it builds a segment in /dev/shm can no
    longer leave one half-built that every later participant of the machine waits for;
  - discovery by unicast to 127.0.0.1 (no multicast): the initial peers are the ports of the
    first 32 participants of the domain, as LOCALHOST's (rmw_fastrtps' maxInitialPeersRange).
  The domain (ROS_DOMAIN_ID, claimed per test run by conftest.py) keeps runs apart.
  Its writers and its participants' announcement period are the package profile's
  (config/fastdds.xml, which a profile of one's own replaces: test_isolation.py checks that
  this one keeps them).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <maxInitialPeersRange>32</maxInitialPeersRange>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="test_localhost_udp" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>loopback_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>1</sec>
            <nanosec>0</nanosec>
          </leaseAnnouncement>
        </discovery_config>
        <metatrafficUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="mobile_robot_control_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
