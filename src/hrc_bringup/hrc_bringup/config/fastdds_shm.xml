<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS (2.14, rmw_fastrtps_cpp) profile for the hrc node graph on one machine.

  Why: an organized D415 cloud (640x480 points x 16 B = 4.9 MB) at 30 Hz does not fit the
  default shared-memory segment (0.5 MB), so Fast DDS falls back to fragmenting it over UDP
  and frames are dropped. One large SHM segment per participant carries whole frames.
  UDPv4 stays enabled (after SHM) so tools on other hosts still discover the graph.
  Loaded through FASTRTPS_DEFAULT_PROFILES_FILE by hrc_bringup.ros_env.

  Measured (two processes, 150 random 4.9 MB PointCloud2 at 30 Hz, best-effort depth-1 reader,
  a throwaway pub/sub script; `hrc bench graph` re-checks it in the graph, case process_640x480):
    Fast DDS defaults                          0 / 150 received
    48 MB segment, port queue 64               88-106 / 150, p50 13 ms
    + port queue 1024                          139 / 150, p99 123 ms
    + port queue 1024 + maxMessageSize 16 MB   150 / 150 (4 runs), p50 12-13 ms, p99 17-23 ms
  A frame travels as many SHM buffers (fragments); each takes a slot of the reader's port
  queue, so 64 slots overflowed and best-effort frames were lost. maxMessageSize lets the SHM
  transport carry bigger pieces (it must stay <= segment_size).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>hrc_shm</transport_id>
        <type>SHM</type>
        <!-- 48 MB: room for several 5 MB frames in flight per participant (tmpfs, lazily backed). -->
        <segment_size>50331648</segment_size>
        <port_queue_capacity>1024</port_queue_capacity>
        <maxMessageSize>16777216</maxMessageSize>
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
