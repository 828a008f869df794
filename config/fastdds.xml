<?xml version="1.0" encoding="UTF-8" ?>
<!--
  mobile_robot_control's Fast DDS profile (mobile_robot_control/dds.py), used by the package's
  executables when no Fast DDS profile of your own is configured:
  - reliable writers announce what they have sent (a heartbeat) every 0.1 s instead of Fast
    DDS's default 3 s, so that a subscriber acknowledges a node's last messages within about
    0.1 s at its end (the node waits for that: a lost message is sent again only while its
    publisher exists);
  - participants announce themselves every 1 s instead of every 3 s. With unicast discovery
    (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) a participant does not answer a late joiner's
    announcements: a node started 1-2 s after another matched it 1.5-2.6 s later (measured),
    and a lockstep loop started by hand lost its first steps for that long; with 1 s, 1 s at
    most (benchmarks/RESULTS.md, "Discovery"). Every 0.25 s matched in 0.35 s but slowed a
    1 kHz effort chain (p50 +0.08 ms, 0.5-1.8 % of periods missed against 0.1-0.4 %).
    Multicast discovery (SUBNET) was quick either way.
  Your own profile (FASTRTPS_DEFAULT_PROFILES_FILE, or DEFAULT_FASTRTPS_PROFILES.xml in the
  working folder) replaces this one.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="mobile_robot_control_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>1</sec>
            <nanosec>0</nanosec>
          </leaseAnnouncement>
        </discovery_config>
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
