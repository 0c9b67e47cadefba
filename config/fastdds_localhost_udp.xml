<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile: discovery confined to this host, over UDP only (no shared memory).

  What ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST gives (unicast discovery to 127.0.0.1, the
  ports of participants 0-31, no multicast), but without the shared-memory transport that
  rmw_fastrtps always adds for LOCALHOST: Fast DDS 2.14's shared memory can leave a process
  restarted after a crash receiving nothing (eProsima/Fast-DDS#5053, #5469). Used with
  ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT (rmw_fastrtps then leaves the participant to
  this profile); run_stack and the launch file choose it for their nodes when the environment
  asks for LOCALHOST (tools/run_stack/dds.py, docs/operation.md "DDS transport").
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>ros_sphere_robot_udp</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="ros_sphere_robot_localhost_udp" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>ros_sphere_robot_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <!-- a unicast metatraffic locator: no default multicast one -->
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4/>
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
  </profiles>
</dds>
