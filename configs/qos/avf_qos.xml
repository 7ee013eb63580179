<?xml version="1.0" encoding="UTF-8" ?>
<!--
  QoS profiles of the adaptive virtual fixture system: the four classes of
  ARCHITECTURE.md (control, stream, latched, telemetry), each as a data_writer and a
  data_reader profile of the same name, plus the participant profile.
  Selected by name in code (common/include/avf/topics.hpp); the file is found through
  FASTDDS_DEFAULT_PROFILES_FILE (set by the supervisor and the systemd units) or the
  dds.profiles_file configuration key. docs/topics.md explains every choice.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- UDP only (loopback on one machine), no shared-memory transport: Fast DDS 2.9's
         shared-memory transport can destroy and recreate a live process's port when
         that process does not answer the port health check in time (a loaded
         machine), and a process restarted while others ran then heard nobody, or no
         reliable topic (seen in the test sim_lab_logger_kill before this change).
         No data sharing either (every profile below sets it OFF): its notification
         segments hold an interprocess mutex each reader locks; a reader killed while
         it held one made robot-driver's next write wait for it and end in an uncaught
         "Interprocess mutex timeout" (std::terminate), so killing any process that
         reads RobotState could take the robot's driver down with it (seen in CI,
         path_server_wiring, after a SIGKILLed peer). docs/topics.md, Transport. -->
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>avf_udp</transport_id>
        <type>UDPv4</type>
        <!-- 4 MB (Linux's rmem_max here; the kernel caps a larger request): the default
             208 kB holds about 30 ms of the logger's 1 kHz topics, and a logger
             descheduled longer on a loaded machine lost samples. -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="avf_participant" is_default_profile="true">
      <rtps>
        <name>avf</name>
        <userTransports><transport_id>avf_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <!-- A killed process is forgotten within 3 s, so its restart is clean. -->
            <leaseDuration><sec>3</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
            <initialAnnouncements><count>5</count><period><sec>0</sec><nanosec>100000000</nanosec></period></initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- control: RobotState, HandWrench at 1 kHz. Only the newest sample matters; a
         lost one is replaced a millisecond later, so no retransmission. Over UDP like
         every topic (no data sharing: see above). No liveliness lease (see command).
         No deadline: nothing acts on a missed one (robot-driver has its own watchdog), and
         Fast DDS restarts a deadline timer on every write and every received sample. -->
    <data_writer profile_name="control">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="control">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- command: FixtureCommand at 1 kHz: control, plus a liveliness lease. The
         middleware asserts the writer every 50 ms; a writer not heard for 300 ms (its
         process stopped or killed) is not alive, and robot-driver stops waiting for it
         in lockstep (docs/robot.md, "The watchdog in lockstep"), long before the 3 s
         participant lease unmatches it. Readers request the same lease, so a writer
         that offers none (a program with default QoS) does not match them.
         Only this topic has a lease: Fast DDS 2.9 renews every automatic-liveliness
         writer a reader participant tracks when any one participant asserts its own
         (eProsima/Fast-DDS issue 4373, fixed after 2.9), so a lease on HandWrench too
         made sim-operator's assertions keep a stopped fixture-controller "alive" in
         robot-driver (test robot_driver_lockstep_watchdog_lab_stop). -->
    <data_writer profile_name="command">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>0</sec><nanosec>300000000</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>50000000</nanosec></announcement_period>
        </liveliness>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="command">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>0</sec><nanosec>300000000</nanosec></lease_duration>
        </liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- stream: EMG frames, activation, pedal, console commands. Every sample counts
         (the moving average and the clutch need them all): reliable, 2.56 s of
         history at 100 Hz. The writer is transient-local so that a restarted
         experiment-logger (whose readers of the topics with a seq ask for it) gets what
         was published while it was down, up to that history; every other reader is
         volatile and gets nothing old (docs/logger.md, "Restart", sizes the memory). -->
    <data_writer profile_name="stream">
      <times><heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod></times>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="stream">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- latched: Path, Calibration, FixtureParameters, SessionState. A process that
         starts or restarts later receives the current value at once. The path can be
         megabytes: published asynchronously so fragmentation never blocks a writer. -->
    <data_writer profile_name="latched">
      <times><heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod></times>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="latched">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <!-- telemetry: FixtureState, heartbeats, diagnostics, device status. The control
         loop never blocks on it (keep-last, so write() never waits for readers);
         reliable with two seconds of history at 1 kHz so the logger loses no sample
         under normal load. Asynchronous: a middleware thread sends what fc-telemetry
         wrote in its 10 ms batch together. (Synchronous sending was tried and measured
         no faster, bench_lab Task 1: 4.49 / 4.47 x real time; the real-time soak of
         that CI run had one SAFE entry no stall explained, so it was not kept.) -->
    <data_writer profile_name="telemetry">
      <times><heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod></times>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2000</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>0</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="telemetry">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2000</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
