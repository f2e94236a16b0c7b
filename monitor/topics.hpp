#pragma once
// The topics of a run, their types and the QoS the roles use, read from the XML profiles
// that idl/bus loads (the built-in deploy/fastdds/profiles.xml, or $DANCERL_PROFILES), so
// `dancerl topics` shows what the processes actually run with.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/common/error.hpp"

namespace dancerl::monitor {

// One topic: its name (idl/wire), the generated type, who writes and who reads it, and the
// profile names the roles pass to bus::Writer / bus::Reader.
struct TopicSpec {
  std::string topic;
  std::string type;  // the DDS type name, from the generated type support
  std::string writers, readers;
  std::string writer_profile, reader_profile;
};
const std::vector<TopicSpec>& topic_specs();

// One endpoint's QoS as the profile sets it (Fast DDS defaults where the profile is silent).
struct EndpointQos {
  std::string profile;
  std::string reliability;    // RELIABLE | BEST_EFFORT
  double max_blocking_s = 0;  // reliable writers: how long write() may block
  std::string durability;     // VOLATILE | TRANSIENT_LOCAL | ...
  std::string history;        // KEEP_LAST | KEEP_ALL
  int depth = 0;              // KEEP_LAST depth
  int max_samples = 0;        // resource limits, -1 or 0: unlimited
  int max_instances = 0;
  int max_samples_per_instance = 0;
  std::string liveliness;     // AUTOMATIC | MANUAL_BY_...
  double lease_s = 0;         // infinity when unset
  double announcement_s = 0;  // writers
  std::string publish_mode;   // writers: SYNCHRONOUS | ASYNCHRONOUS
  std::string memory_policy;  // history memory policy
};

struct TopicQos {
  TopicSpec spec;
  EndpointQos writer, reader;
};

// Loads the profiles (bus::load_profiles) and reads every topic's writer and reader profile;
// fails naming a profile the XML lacks.
Result<std::vector<TopicQos>> describe_topics(const std::string& profiles_file = "");

std::string topics_text(const std::vector<TopicQos>& topics);
nlohmann::json topics_json(const std::vector<TopicQos>& topics);

}  // namespace dancerl::monitor
