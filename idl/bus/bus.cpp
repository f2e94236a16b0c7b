#include "idl/bus/bus.hpp"
#include "idl/bus/shm_cleanup.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace dancerl::bus {

namespace dds = eprosima::fastdds::dds;

namespace {
std::once_flag g_profiles_once;
Status g_profiles_status;
}  // namespace

Status load_profiles(const std::string& profiles_file) {
  std::call_once(g_profiles_once, [&] {
    std::string path = profiles_file;
    if (path.empty()) {
      if (const char* env = std::getenv("DANCERL_PROFILES"); env != nullptr && *env != '\0')
        path = env;
    }
    auto* factory = dds::DomainParticipantFactory::get_instance();
    if (path.empty()) {
      const std::string& xml = embedded_profiles();
      if (factory->load_XML_profiles_string(xml.data(), xml.size()) != ReturnCode_t::RETCODE_OK)
        g_profiles_status = fail("the built-in Fast DDS XML profiles do not parse");
      return;
    }
    if (!std::ifstream(path)) {
      g_profiles_status = fail_file(path, "cannot open the Fast DDS XML profiles");
      return;
    }
    if (factory->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK)
      g_profiles_status = fail_file(path, "not a valid Fast DDS XML profiles file");
  });
  return g_profiles_status;
}

Result<std::shared_ptr<Participant>> Participant::create(const BusOptions& options) {
  clean_stale_shared_memory_once();  // files left in /dev/shm by killed processes (shm_cleanup.hpp)
  if (auto loaded = load_profiles(options.profiles_file); !loaded)
    return std::unexpected(loaded.error());
  if (options.domain < 0 || options.domain > 232)
    return fail("DDS domain " + std::to_string(options.domain) + " is out of range 0..232");
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK)
    return fail("no participant profile '" + options.participant_profile + "' in the XML profiles");
  qos.name(options.name);
  if (options.security.enabled()) {
    // Checked with OpenSSL first: a bad file is one clear error, not a Fast DDS log.
    auto properties = security_properties(options.security);
    if (!properties) return std::unexpected(properties.error());
    for (const auto& [name, value] : *properties) qos.properties().properties().emplace_back(name, value);
  }
  std::shared_ptr<Participant> p(new Participant());
  p->domain_ = options.domain;
  p->identity_ = options.security.enabled() ? options.security.identity : std::string();
  // StatusMask::none(): a participant listener would otherwise swallow the readers'
  // on_data_available (docs/operations.md, "Troubleshooting").
  p->participant_ = factory->create_participant(options.domain, qos, nullptr,
                                                dds::StatusMask::none());
  if (p->participant_ == nullptr && options.security.enabled())
    return fail("cannot create a secure DDS participant on domain " + std::to_string(options.domain) +
                " with identity '" + options.security.identity + "' of " + options.security.dir +
                " (Fast DDS refused the security material; see its log above)");
  if (p->participant_ == nullptr)
    return fail("cannot create a DDS participant on domain " + std::to_string(options.domain));
  p->publisher_ = p->participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  p->subscriber_ = p->participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (p->publisher_ == nullptr || p->subscriber_ == nullptr)
    return fail("cannot create a DDS publisher/subscriber");
  return p;
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

Result<dds::Topic*> Participant::topic(const std::string& name, dds::TypeSupport type) {
  std::lock_guard lock(mutex_);
  const std::string type_name = type.get_type_name();
  if (participant_->find_type(type_name).empty() &&
      type.register_type(participant_) != ReturnCode_t::RETCODE_OK)
    return fail("cannot register DDS type " + type_name);
  if (auto* existing = participant_->lookup_topicdescription(name); existing != nullptr) {
    if (existing->get_type_name() != type_name)
      return fail("topic " + name + " already exists with type " + existing->get_type_name());
    return static_cast<dds::Topic*>(existing);
  }
  auto* topic = participant_->create_topic(name, type_name, dds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) return fail("cannot create DDS topic " + name);
  return topic;
}

}  // namespace dancerl::bus
