<?xml version="1.0" encoding="UTF-8"?>
<!--
  railwind's default Fast DDS profile: the ROS 2 graph is reachable only from this host.
  Shared memory between processes, UDPv4 on the loopback interface only (interface allow-list),
  discovery by unicast to 127.0.0.1 (no multicast), so no DDS socket is bound to 0.0.0.0 or to an
  external address. Applied by every railwind command and node (railwind_ros/dds.py) unless
  RAILWIND_NETWORK=open or FASTRTPS_DEFAULT_PROFILES_FILE names another profile.
  maxInitialPeersRange: discovery probes the ports of the first 32 participants of the domain on
  127.0.0.1 (a railwind graph with its tools is about 10).
  heartbeatPeriod (every writer; Fast DDS's default is 3 s): a reliable sample lost on its way (a full
  shared-memory port queue under load) is repaired only after the writer's next heartbeat. At 3 s that
  repair wait was the whole p99 of the 100-site load, bare relay processes included (p99 2.78 s, median
  0.13 s); at 100 ms the bare relays' p99 is 0.23 s, for 126 us of CPU per reading against 115 us
  (railwind bench graph, load section, same machine).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>railwind_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>railwind_udp_loopback</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="railwind_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>railwind_shm</transport_id>
          <transport_id>railwind_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
    <data_writer profile_name="railwind_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
