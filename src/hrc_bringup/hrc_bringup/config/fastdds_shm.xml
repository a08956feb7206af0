<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS (2.14, rmw_fastrtps_cpp) profile for the hrc node graph on one machine.

  Why: an organized D415 cloud (640x480 points x 16 B = 4.9 MB) at 30 Hz does not fit the
  default shared-memory segment (0.5 MB), so Fast DDS falls back to fragmenting it over UDP
  and frames are dropped. One large SHM segment per participant carries whole frames.
  UDPv4 stays enabled (after SHM) so tools on other hosts still discover the graph.
  Loaded through FASTRTPS_DEFAULT_PROFILES_FILE by hrc_bringup.ros_env.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>hrc_shm</transport_id>
        <type>SHM</type>
        <!-- 48 MB: room for several 5 MB frames in flight per participant (tmpfs, lazily backed). -->
        <segment_size>50331648</segment_size>
        <port_queue_capacity>64</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>hrc_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="hrc_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>hrc_shm</transport_id>
          <transport_id>hrc_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <data_writer profile_name="hrc_writer" is_default_profile="true">
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="hrc_reader" is_default_profile="true">
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
