<?xml version="1.0" encoding="UTF-8" ?>
<!--
  mrm default Fast DDS profile: every transport on 127.0.0.1 only, no multicast on
  other interfaces. Used by `mrm launch`, `mrm can-bench`, the tests and the benchmarks
  (FASTRTPS_DEFAULT_PROFILES_FILE / FASTDDS_DEFAULT_PROFILES_FILE), together with
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. Opting into the network is a launcher flag (network).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>mrm_udp_loopback</transport_id>
        <type>UDPv4</type>
        <!-- discovery reaches participants 0..31 of the domain on 127.0.0.1 (default 4: a graph of
             more than ~4 processes then misses pairs of later participants) -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>mrm_shm</transport_id>
        <type>SHM</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="mrm_localhost" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>mrm_udp_loopback</transport_id>
          <transport_id>mrm_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <!-- participants announce themselves every 0.25 s (default 3 s): a process that starts after
               another's initial announcements is otherwise matched at that one's next announcement,
               1-3 s later (the launcher's readiness gate waited 3.3-3.5 s for the composed process's nodes;
               0.4-1.3 s with this). Cost: one announcement to the 32 peer ports per process 4 times a second. -->
          <discovery_config>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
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
    <!-- reliable writers send a periodic heartbeat every 50 ms while a sample is unacknowledged (default 3 s):
         a node that waits at its end until its last /diagnostics status was acknowledged (the final counts of
         a run) waited ≈ 0.6 s for the next heartbeat's acknack (the launcher's exit after a run). Cost: at
         most 20 heartbeats a second per writer while it has unacknowledged samples (a 1 kHz cycle topic
         read over DDS carries 1000 samples a second, each with its own piggybacked heartbeat). -->
    <data_writer profile_name="mrm_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
