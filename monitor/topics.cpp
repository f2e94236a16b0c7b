#include "monitor/topics.hpp"

#include <fastrtps/attributes/PublisherAttributes.h>
#include <fastrtps/attributes/SubscriberAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "idl/bus/bus.hpp"
#include "idl/policyPubSubTypes.h"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/policy_wire.hpp"
#include "idl/wire/wire.hpp"

namespace dancerl::monitor {

namespace {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::xmlparser::XMLP_ret;
using eprosima::fastrtps::xmlparser::XMLProfileManager;

template <class PubSubType>
std::string type_name() {
  return PubSubType().getName();
}

double seconds(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite ||
      d.seconds == eprosima::fastrtps::Duration_t::INFINITE_SECONDS)
    return std::numeric_limits<double>::infinity();
  return d.seconds + d.nanosec * 1e-9;
}

std::string reliability(dds::ReliabilityQosPolicyKind k) {
  return k == dds::RELIABLE_RELIABILITY_QOS ? "RELIABLE" : "BEST_EFFORT";
}
std::string durability(dds::DurabilityQosPolicyKind k) {
  switch (k) {
    case dds::VOLATILE_DURABILITY_QOS:
      return "VOLATILE";
    case dds::TRANSIENT_LOCAL_DURABILITY_QOS:
      return "TRANSIENT_LOCAL";
    case dds::TRANSIENT_DURABILITY_QOS:
      return "TRANSIENT";
    case dds::PERSISTENT_DURABILITY_QOS:
      return "PERSISTENT";
  }
  return "?";
}
std::string liveliness(dds::LivelinessQosPolicyKind k) {
  switch (k) {
    case dds::AUTOMATIC_LIVELINESS_QOS:
      return "AUTOMATIC";
    case dds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS:
      return "MANUAL_BY_PARTICIPANT";
    case dds::MANUAL_BY_TOPIC_LIVELINESS_QOS:
      return "MANUAL_BY_TOPIC";
  }
  return "?";
}
std::string memory_policy(rtps::MemoryManagementPolicy_t p) {
  switch (p) {
    case rtps::PREALLOCATED_MEMORY_MODE:
      return "PREALLOCATED";
    case rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE:
      return "PREALLOCATED_WITH_REALLOC";
    case rtps::DYNAMIC_RESERVE_MEMORY_MODE:
      return "DYNAMIC_RESERVE";
    case rtps::DYNAMIC_REUSABLE_MEMORY_MODE:
      return "DYNAMIC_REUSABLE";
  }
  return "?";
}

// The parts common to writer and reader attributes.
template <class Attributes>
EndpointQos common(const std::string& profile, const Attributes& a) {
  EndpointQos q;
  q.profile = profile;
  q.reliability = reliability(a.qos.m_reliability.kind);
  q.max_blocking_s = seconds(a.qos.m_reliability.max_blocking_time);
  q.durability = durability(a.qos.m_durability.kind);
  q.history = a.topic.historyQos.kind == dds::KEEP_ALL_HISTORY_QOS ? "KEEP_ALL" : "KEEP_LAST";
  q.depth = a.topic.historyQos.depth;
  q.max_samples = a.topic.resourceLimitsQos.max_samples;
  q.max_instances = a.topic.resourceLimitsQos.max_instances;
  q.max_samples_per_instance = a.topic.resourceLimitsQos.max_samples_per_instance;
  q.liveliness = liveliness(a.qos.m_liveliness.kind);
  q.lease_s = seconds(a.qos.m_liveliness.lease_duration);
  q.memory_policy = memory_policy(a.historyMemoryPolicy);
  return q;
}

std::string duration_text(double s) {
  if (std::isinf(s)) return "infinite";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}

std::string limit_text(int n) {
  return n <= 0 ? "unlimited" : std::to_string(n);
}

nlohmann::json duration_json(double s) {
  return std::isinf(s) ? nlohmann::json(nullptr) : nlohmann::json(s);
}

std::string qos_line(const EndpointQos& q, bool writer) {
  std::ostringstream out;
  out << q.reliability;
  if (writer && q.reliability == "RELIABLE")
    out << " (write blocks at most " << duration_text(q.max_blocking_s) << ")";
  out << ", " << q.durability << ", " << q.history;
  if (q.history == "KEEP_LAST") out << " " << q.depth;
  if (q.max_samples > 0 || q.max_instances > 0)
    out << ", max samples " << limit_text(q.max_samples) << " / instances "
        << limit_text(q.max_instances) << " / per instance "
        << limit_text(q.max_samples_per_instance);
  out << ", liveliness " << q.liveliness << " lease " << duration_text(q.lease_s);
  if (writer) {
    if (!std::isinf(q.lease_s))
      out << " (announced every " << duration_text(q.announcement_s) << ")";
    out << ", " << q.publish_mode << " publishing";
  }
  out << ", memory " << q.memory_policy;
  return out.str();
}

nlohmann::json qos_json(const EndpointQos& q, bool writer) {
  nlohmann::json j = {{"profile", q.profile},
                      {"reliability", q.reliability},
                      {"durability", q.durability},
                      {"history", q.history},
                      {"depth", q.depth},
                      {"max_samples", q.max_samples},
                      {"max_instances", q.max_instances},
                      {"max_samples_per_instance", q.max_samples_per_instance},
                      {"liveliness", q.liveliness},
                      {"lease_s", duration_json(q.lease_s)},
                      {"memory_policy", q.memory_policy}};
  if (writer) {
    j["max_blocking_s"] = duration_json(q.max_blocking_s);
    j["announcement_s"] = duration_json(q.announcement_s);
    j["publish_mode"] = q.publish_mode;
  }
  return j;
}

}  // namespace

const std::vector<TopicSpec>& topic_specs() {
  // The profile names are the ones the roles pass (learner/, actor/, evaluator/).
  static const std::vector<TopicSpec> specs = {
      {wire::kStatusTopic, type_name<msg::StatusPubSubType>(), "every process",
       "monitor, learner, evaluator", "status_writer", "status_reader"},
      {wire::kCatalogTopic, type_name<msg::CatalogPubSubType>(), "learner", "actors, evaluator",
       "catalog_writer", "catalog_reader"},
      {wire::kWeightsTopic, type_name<msg::WeightsPubSubType>(), "learner", "actors, evaluator",
       "weights_writer", "weights_reader"},
      {wire::kProgressTopic, type_name<msg::ProgressPubSubType>(), "learner", "actors",
       "progress_writer", "progress_reader"},
      {wire::kTrajectoriesTopic, type_name<msg::TrajectoryPubSubType>(), "actors",
       "learner, evaluator", "trajectory_writer", "trajectory_reader"},
      {wire::kIterationsTopic, type_name<msg::IterationPubSubType>(), "learner",
       "evaluator, launcher, monitor", "iteration_writer", "iteration_reader"},
      // The policy job's (idl/policy.idl), on the profiles of the topics they mirror.
      {wire::kMotionsTopic, type_name<msg::MotionCatalogPubSubType>(), "policy learner", "actors",
       "catalog_writer", "catalog_reader"},
      {wire::kPolicyWeightsTopic, type_name<msg::PolicyWeightsPubSubType>(), "policy learner",
       "actors, evaluator", "weights_writer", "weights_reader"},
      {wire::kPolicyProgressTopic, type_name<msg::ProgressPubSubType>(), "policy learner", "actors",
       "progress_writer", "progress_reader"},
      {wire::kRolloutsTopic, type_name<msg::RolloutPubSubType>(), "actors", "policy learner",
       "trajectory_writer", "trajectory_reader"},
  };
  return specs;
}

Result<std::vector<TopicQos>> describe_topics(const std::string& profiles_file) {
  if (auto loaded = bus::load_profiles(profiles_file); !loaded)
    return std::unexpected(loaded.error());
  std::vector<TopicQos> out;
  for (const TopicSpec& spec : topic_specs()) {
    TopicQos t;
    t.spec = spec;
    eprosima::fastrtps::PublisherAttributes w;
    if (XMLProfileManager::fillPublisherAttributes(spec.writer_profile, w, false) !=
        XMLP_ret::XML_OK)
      return fail("no data_writer profile '" + spec.writer_profile + "' (topic " + spec.topic +
                  ") in the Fast DDS XML profiles");
    t.writer = common(spec.writer_profile, w);
    t.writer.announcement_s = seconds(w.qos.m_liveliness.announcement_period);
    t.writer.publish_mode =
        w.qos.m_publishMode.kind == dds::ASYNCHRONOUS_PUBLISH_MODE ? "ASYNCHRONOUS" : "SYNCHRONOUS";
    eprosima::fastrtps::SubscriberAttributes r;
    if (XMLProfileManager::fillSubscriberAttributes(spec.reader_profile, r, false) !=
        XMLP_ret::XML_OK)
      return fail("no data_reader profile '" + spec.reader_profile + "' (topic " + spec.topic +
                  ") in the Fast DDS XML profiles");
    t.reader = common(spec.reader_profile, r);
    out.push_back(std::move(t));
  }
  return out;
}

std::string topics_text(const std::vector<TopicQos>& topics) {
  std::ostringstream out;
  for (const TopicQos& t : topics) {
    out << t.spec.topic << "  " << t.spec.type << "  (" << t.spec.writers << " -> "
        << t.spec.readers << ")\n";
    out << "  writer " << t.writer.profile << ": " << qos_line(t.writer, true) << "\n";
    out << "  reader " << t.reader.profile << ": " << qos_line(t.reader, false) << "\n";
  }
  return out.str();
}

nlohmann::json topics_json(const std::vector<TopicQos>& topics) {
  nlohmann::json j = nlohmann::json::array();
  for (const TopicQos& t : topics)
    j.push_back({{"topic", t.spec.topic},
                 {"type", t.spec.type},
                 {"writers", t.spec.writers},
                 {"readers", t.spec.readers},
                 {"writer", qos_json(t.writer, true)},
                 {"reader", qos_json(t.reader, false)}});
  return j;
}

}  // namespace dancerl::monitor
