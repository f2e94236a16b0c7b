<?xml version="1.0" encoding="UTF-8"?>
<!-- dancerl with big models (weights and trajectories of tens of MB; the learner has the
     actors of a model above 8 Mi parameters send no score gradients, so that a trajectory
     stays within the segment below): larger socket
     buffers (16 MiB) so that fewer UDP fragments are dropped and resent, and a 64 MiB
     shared-memory segment so that processes on one host exchange a whole trajectory
     through shared memory. The kernel caps socket buffers at net.core.rmem_max /
     wmem_max (212992 bytes by default on Debian): raise them on every host first,
       sysctl -w net.core.rmem_max=16777216 net.core.wmem_max=16777216
     (or a file in /etc/sysctl.d/). Discovery is SIMPLE (multicast), as the built-in
     profiles. Same QoS as the built-in profiles.xml.
     Use: DANCERL_PROFILES=/path/to/large-data.xml dancerl learner ... -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>dancerl_shm_large</transport_id>
        <type>SHM</type>
        <segment_size>67108864</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>dancerl_udp_large</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>16777216</sendBufferSize>
        <receiveBufferSize>16777216</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="dancerl_participant" is_default_profile="true">
      <rtps>
        <name>dancerl</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>dancerl_shm_large</transport_id>
          <transport_id>dancerl_udp_large</transport_id>
        </userTransports>
        <sendSocketBufferSize>16777216</sendSocketBufferSize>
        <listenSocketBufferSize>16777216</listenSocketBufferSize>
      </rtps>
    </participant>

    <!-- dancerl/status: best effort heartbeats with a liveliness lease -->
    <data_writer profile_name="status_writer">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>5</sec></lease_duration>
          <announcement_period><sec>1</sec></announcement_period>
        </liveliness>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
    </data_writer>
    <data_reader profile_name="status_reader">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>5</sec></lease_duration>
        </liveliness>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
    </data_reader>

    <!-- dancerl/catalog: the music, once per run; late joiners get it -->
    <data_writer profile_name="catalog_writer">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>2</sec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="catalog_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <!-- dancerl/weights: the newest version only; late joiners get it -->
    <data_writer profile_name="weights_writer">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>2</sec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="weights_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <!-- dancerl/progress: which tasks of the version are done (newest only) -->
    <data_writer profile_name="progress_writer">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>2</sec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="progress_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <!-- dancerl/trajectories: every sample reaches the learner; bounded so a stuck reader
         cannot grow a writer without limit (write() then fails after max_blocking_time) -->
    <data_writer profile_name="trajectory_writer">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>2</sec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
      </qos>
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>32</max_samples><max_instances>1</max_instances><max_samples_per_instance>32</max_samples_per_instance></resourceLimitsQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="trajectory_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>32</max_samples><max_instances>1</max_instances><max_samples_per_instance>32</max_samples_per_instance></resourceLimitsQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <!-- dancerl/iterations: the last 16 iterations for a monitor that joins late -->
    <data_writer profile_name="iteration_writer">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>2</sec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <!-- A record lost on the way (or sent before the reader had matched) is repaired at the
           next heartbeat: 0.5 s rather than Fast DDS's 3 s, so that a learner's wait for its
           acknowledgment (1 s per iteration, at exit) covers a repair. -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>500000000</nanosec></heartbeatPeriod>
      </times>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="iteration_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
      </topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
