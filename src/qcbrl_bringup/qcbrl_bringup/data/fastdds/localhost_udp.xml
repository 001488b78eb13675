<?xml version="1.0" encoding="UTF-8" ?>
<!--
  qcbrl's default Fast DDS profile: discovery and data on this host only, over UDP on the loopback
  interface, without the shared-memory transport. `qcbrl system` uses it (with
  ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT, so that rmw_fastrtps applies it unchanged) instead
  of ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, which always adds shared memory: over shared memory a
  node that hung and was killed and started again can stay deaf to every request
  (eProsima/Fast-DDS#5053; docs/reliability.md, "Node restarts and shared memory").
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>qcbrl_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- participants 0..31 on this host are probed, as rmw_fastrtps does for LOCALHOST -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <!-- 4 MiB socket buffers: a camera frame (230-310 KB) is several 64 KB datagrams, and
             with the kernel's default 208 KiB receive buffer bursts of them are dropped (lost
             best-effort frames, decisions waiting for decision_timeout). The kernel caps these
             at net.core.rmem_max / wmem_max (qcbrl system warns when those are smaller). -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="qcbrl_localhost_udp" is_default_profile="true">
      <rtps>
        <builtin>
          <!-- a unicast locator and no multicast one: no discovery multicast at all -->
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
        <userTransports>
          <transport_id>qcbrl_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
