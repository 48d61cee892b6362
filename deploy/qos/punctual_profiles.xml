<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS QoS profiles of the Punctual data space (names in
  service/dds/include/punctual/dds/Names.hpp; topics in idl/README.md).
  Every executable loads this file explicitly and fails when it does not load or lacks a
  profile it names.

  Sizing: a fleet has hundreds of robots and thousands of tasks. Robot-keyed topics hold
  one instance per robot, environment-keyed topics one per environment, so max_instances
  5000 on writers and readers leaves a wide margin over the Fast DDS default of 10.
  That is robots at once: agent writers unregister the robots whose task ended longest ago
  when they reach it, a departed writer's instances are reused, the service's writers
  unregister the robots they wrote to least recently, and refused samples are logged and
  counted (idl/README.md, "Fleet size and instance limits").
  Reliable writers send a heartbeat every 100 ms so a lost last sample is repaired well
  under a second (the default is 3 s). Writers assert liveliness automatically with a 2 s
  lease: the service learns that an agent died about 2 s after its last assertion.

  Socket buffers (every profile, so the service's and the agents'): 4 MiB to receive, 1 MiB
  to send, instead of the system default (net.core.rmem_default, often 212,992 bytes, which
  dropped datagrams at 3,000 robots x 10 Hz). Linux caps what a socket may ask at
  net.core.rmem_max / net.core.wmem_max (silently): the operator sets at least
    sysctl -w net.core.rmem_max=4194304 net.core.wmem_max=1048576
  (persist it in /etc/sysctl.d/). punctual-service logs event=socket_buffer_capped at start
  when the kernel's cap is below what its profile asks. Builtin transports take the
  participant's send/listenSocketBufferSize; the transports declared here their own
  sendBufferSize/receiveBufferSize.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <!-- Participants of one process talk through the transport like separate processes do.
       Fast DDS 2.9's intra-process shortcut deadlocked here between the discovery and
       liveliness endpoints of several participants in one process (seen in the latency
       bench while deleting a reader); tests and benches then also measure the real path. -->
  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>

  <profiles>
    <transport_descriptors>
      <!-- One host only: UDPv4 bound to the loopback interface. -->
      <transport_descriptor>
        <transport_id>punctual_udp_loopback</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>1048576</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <!-- UDPv4 on every interface. -->
      <transport_descriptor>
        <transport_id>punctual_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>1048576</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
      <!-- IPv6: UDPv6 bound to the loopback interface (::1), and on every interface. A
           participant whose dds.discovery names an IPv6 server ([2001:db8::1]:11811) and
           whose profile has no UDPv6 transport gets one added, a copy of its UDPv4 one
           (README, "Discovery servers over IPv6"); these are for IPv6-only profiles. -->
      <transport_descriptor>
        <transport_id>punctual_udp6_loopback</transport_id>
        <type>UDPv6</type>
        <sendBufferSize>1048576</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>::1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>punctual_udp6</transport_id>
        <type>UDPv6</type>
        <sendBufferSize>1048576</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- Deployment: the Fast DDS default transports (UDPv4 on every interface, shared memory). -->
    <participant profile_name="punctual_participant">
      <rtps>
        <name>punctual</name>
        <sendSocketBufferSize>1048576</sendSocketBufferSize>
        <listenSocketBufferSize>4194304</listenSocketBufferSize>
      </rtps>
    </participant>

    <!-- UDPv4 on every interface and no shared memory: containers and network namespaces,
         where processes may share /dev/shm but not a network, so that shared memory would
         bypass the network they are meant to use. -->
    <participant profile_name="punctual_participant_udp">
      <rtps>
        <name>punctual_udp</name>
        <userTransports>
          <transport_id>punctual_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Containers (deploy/containers): UDPv4 on every interface, no shared memory, as above,
         and a participant that stops announcing itself is forgotten after 4 s (the default
         is 20 s). A killed service's readers stay matched until then, and the agents'
         KEEP_ALL lifecycle writers wait for their acknowledgements: with the default lease a
         busy fleet filled its 64 samples per robot, stalled, and its tasks were abandoned
         before the restarted service could serve them. -->
    <participant profile_name="punctual_participant_container">
      <rtps>
        <name>punctual_container</name>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>4</sec>
              <nanosec>0</nanosec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
              <nanosec>0</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>punctual_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- One host (tests, single-machine demo): loopback UDPv4 only, no shared memory. -->
    <participant profile_name="punctual_participant_local">
      <rtps>
        <name>punctual_local</name>
        <userTransports>
          <transport_id>punctual_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- IPv6-only sites: UDPv6 on every interface, no UDPv4, no shared memory (as
         punctual_participant_udp). With discovery servers (dds.discovery) of both families
         a UDPv4 transport like it is added for the IPv4 ones. -->
    <participant profile_name="punctual_participant_udp6">
      <rtps>
        <name>punctual_udp6</name>
        <userTransports>
          <transport_id>punctual_udp6</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- One host over IPv6 only (tests): loopback UDPv6 (::1), no UDPv4, no shared memory. -->
    <participant profile_name="punctual_participant_local6">
      <rtps>
        <name>punctual_local6</name>
        <userTransports>
          <transport_id>punctual_udp6_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Lifecycle events (TaskStarted, GoalReached, TaskFinished) and outcomes.
         KEEP_ALL on both sides: no event is overwritten before every matched reader has
         acknowledged it. A writer holds at most 64 samples per robot; when they are all
         unacknowledged, write() blocks up to max_blocking_time and then fails, which the
         agent treats as back-pressure (it retries, then reports the event undelivered),
         never as a silent drop. Acknowledged samples make room for new ones, so the history
         stays bounded (max_samples is 5000 robots x 64, a cap: memory grows from
         allocated_samples as needed). A reader holding 64 unread samples of a robot refuses
         more until it has taken some, and the writer repairs them later: flow control, not
         loss. TRANSIENT_LOCAL on both sides: a service restarted mid-run
         receives each robot's latest events again (the engine ignores replays), and a
         client that joins late still receives the latest outcomes (8 per robot: see
         punctual_outcome_writer). -->
    <data_writer profile_name="punctual_lifecycle_writer">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>320000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>2</sec>
            <nanosec>0</nanosec>
          </lease_duration>
          <announcement_period>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </announcement_period>
        </liveliness>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>10000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="punctual_lifecycle_reader">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>320000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>2</sec>
            <nanosec>0</nanosec>
          </lease_duration>
        </liveliness>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay>
          <sec>0</sec>
          <nanosec>0</nanosec>
        </heartbeatResponseDelay>
      </times>
    </data_reader>

    <!-- Progress: only the latest matters; a lost sample is replaced by the next one. -->
    <data_writer profile_name="punctual_progress_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>2</sec>
            <nanosec>0</nanosec>
          </lease_duration>
          <announcement_period>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </announcement_period>
        </liveliness>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_writer>

    <data_reader profile_name="punctual_progress_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <!-- No liveliness lease asked (the default, infinite; any writer's 2 s offer
             matches it): with a lease, Fast DDS asserts the writer's liveliness and restarts
             the lease timer for every sample received, a third of the receive thread's time
             at 30,000 samples/s. A lost agent is still seen within the 2 s lease by the
             lifecycle readers, which track the same participant's writers. -->
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <!-- A socket and a receive thread of its own (Fast DDS "unique network flows": the
           reader listens on a unicast port allocated for it alone, and writers send its
           samples there). The 30,000 progress samples a second of a 3,000-robot fleet then
           no longer queue in the socket, nor in the thread, that the goals and the other
           lifecycle events arrive on (and the liveliness and acknowledgements of the
           reliable topics). Measured with punctual-bench-load at 3,000 robots: README,
           "Fleet load". -->
      <propertiesPolicy>
        <properties>
          <property>
            <name>fastdds.unique_network_flows</name>
            <value>true</value>
          </property>
        </properties>
      </propertiesPolicy>
    </data_reader>

    <!-- Current state per key (predictions, early warnings, task acceptances, summaries,
         auxiliary commands): a late joiner (an agent restarted mid-task, a dashboard)
         receives the latest sample of every key. Writer AND reader ask for TRANSIENT_LOCAL. -->
    <data_writer profile_name="punctual_state_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>2</sec>
            <nanosec>0</nanosec>
          </lease_duration>
          <announcement_period>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </announcement_period>
        </liveliness>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="punctual_state_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_reader>
    <!-- The service's outputs: predictions, acceptances, summaries, early warnings
         (punctual_output_*, as punctual_state_*) and outcomes (punctual_outcome_*, as
         punctual_lifecycle_*), with OWNERSHIP EXCLUSIVE, so that with a hot standby
         (README, "High availability") a reader takes each robot's samples from one service
         only: the leader, whose writers the service gives the higher ownership strength
         (the later leader is the stronger). A reader of these topics must ask for
         EXCLUSIVE ownership too (Cyclone DDS: dds_qset_ownership(qos,
         DDS_OWNERSHIP_EXCLUSIVE)), or it does not match. -->
    <data_writer profile_name="punctual_output_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <ownership>
          <kind>EXCLUSIVE</kind>
        </ownership>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>2</sec>
            <nanosec>0</nanosec>
          </lease_duration>
          <announcement_period>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </announcement_period>
        </liveliness>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="punctual_output_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <ownership>
          <kind>EXCLUSIVE</kind>
        </ownership>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_reader>
    <!-- The service's outcomes: as the lifecycle writer (KEEP_ALL, an outcome is never
         overwritten before every reader acknowledged it), but at most 8 per robot. A
         TRANSIENT_LOCAL KEEP_ALL writer keeps acknowledged samples too, for late joiners,
         until an instance is full: with 64 per robot the service's RSS grew by about 1 KB
         a finished task for the first 64 tasks of every robot (67 MB at 1,000 robots,
         reached after 27 minutes of 25 s tasks). 8 per robot: a late joiner receives each
         robot's latest 8 outcomes; a reader 8 outcomes of one robot behind makes
         publish_outcome() wait (max_blocking_time), as before at 64. -->
    <data_writer profile_name="punctual_outcome_writer">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>40000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <ownership>
          <kind>EXCLUSIVE</kind>
        </ownership>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>2</sec>
            <nanosec>0</nanosec>
          </lease_duration>
          <announcement_period>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </announcement_period>
        </liveliness>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>10000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="punctual_outcome_reader">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>320000</max_samples>
          <max_instances>5000</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <ownership>
          <kind>EXCLUSIVE</kind>
        </ownership>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>2</sec>
            <nanosec>0</nanosec>
          </lease_duration>
        </liveliness>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay>
          <sec>0</sec>
          <nanosec>0</nanosec>
        </heartbeatResponseDelay>
      </times>
    </data_reader>

    <!-- Requests and replies (estimates): not keyed, every sample matters while it is fresh. -->
    <data_writer profile_name="punctual_request_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>64</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="punctual_request_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>64</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_reader>
  </profiles>
</dds>
