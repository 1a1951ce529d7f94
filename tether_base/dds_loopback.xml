<?xml version="1.0" encoding="UTF-8" ?>
<!-- TetherSim's Fast DDS profile: every participant listens on the loopback interface only.
     ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST keeps discovery on this machine, but Fast DDS's
     built-in UDP transport still binds its unicast and discovery ports on 0.0.0.0, where
     traffic from the network can reach them (seen with ss: 0.0.0.0:7004, :59160, :59161).
     With this profile they bind 127.0.0.1; shared memory carries the data between processes.
     The shared-memory transport gets a larger segment and port queue (see below).
     Used when neither FASTDDS_DEFAULT_PROFILES_FILE nor FASTRTPS_DEFAULT_PROFILES_FILE is set
     (tether_base.dds). -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>tethersim_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>tethersim_shm</transport_id>
        <type>SHM</type>
        <!-- deeper than the defaults (512 KiB, 512 messages): a flood on one topic (a rogue
             publisher answering every state twice) filled the receiving port, samples of
             other topics were dropped there and left to reliability's slower repair -->
        <segment_size>4194304</segment_size>
        <port_queue_capacity>4096</port_queue_capacity>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="tethersim_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>tethersim_shm</transport_id>
          <transport_id>tethersim_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
