#pragma once
// The Bus: typed Writer<T> / Reader<T> over one Fast DDS participant, with every QoS
// taken from the XML profiles by name (deploy/fastdds/profiles.xml, embedded in the
// binary; DANCERL_PROFILES=FILE replaces it). Nothing here hard-codes a QoS.
//
// PubSubType is a fastddsgen-generated type support class (e.g. dancerl::msg::StatusPubSubType);
// PubSubType::type is the message struct.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "idl/bus/security.hpp"

namespace dancerl::bus {

struct BusOptions {
  int domain = 0;
  // QoS profiles: empty means $DANCERL_PROFILES if set, else the profiles built into the
  // binary (deploy/fastdds/profiles.xml at build time).
  std::string profiles_file;
  std::string participant_profile = "dancerl_participant";
  std::string name = "dancerl";  // participant name, shown by discovery tools
  // DDS-Security (security.hpp): empty dir means an unsecured participant.
  SecurityOptions security;
};

// Loads the XML profiles once per process; later calls return the first result.
Status load_profiles(const std::string& profiles_file);

// The XML built into the binary.
const std::string& embedded_profiles();

class Participant {
 public:
  static Result<std::shared_ptr<Participant>> create(const BusOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* dds() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  int domain() const { return domain_; }
  // The DDS-Security identity ("actor", ...); empty for an unsecured participant.
  const std::string& identity() const { return identity_; }
  // Why creating a reader or writer can fail, for its error message.
  std::string entity_failure_hint() const {
    return identity_.empty() ? "is it in the XML profiles?"
                             : "is it in the XML profiles, and do the permissions of identity '" + identity_ +
                                   "' allow it?";
  }

  // Registers the type (once) and returns the topic of that name (created once).
  Result<eprosima::fastdds::dds::Topic*> topic(const std::string& name,
                                               eprosima::fastdds::dds::TypeSupport type);

 private:
  Participant() = default;
  std::mutex mutex_;
  int domain_ = 0;
  std::string identity_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
};

template <class PubSubType>
class Writer {
 public:
  using Message = typename PubSubType::type;

  static Result<std::unique_ptr<Writer>> create(std::shared_ptr<Participant> participant,
                                                const std::string& topic_name,
                                                const std::string& profile) {
    auto topic = participant->topic(topic_name,
                                    eprosima::fastdds::dds::TypeSupport(new PubSubType()));
    if (!topic) return std::unexpected(topic.error());
    auto* writer = participant->publisher()->create_datawriter_with_profile(*topic, profile);
    if (writer == nullptr)
      return fail("cannot create a writer on " + topic_name + " with QoS profile '" + profile + "' (" +
                  participant->entity_failure_hint() + ")");
    return std::unique_ptr<Writer>(new Writer(std::move(participant), writer, topic_name));
  }
  ~Writer() { participant_->publisher()->delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Publishes one message. A reliable writer blocks at most the profile's
  // max_blocking_time when readers lag; a failed write is counted and reported, never fatal.
  Status write(const Message& message) {
    if (writer_->write(const_cast<Message*>(&message))) return {};
    failed_writes_.fetch_add(1);
    return fail("write to " + topic_name_ + " failed (readers not keeping up?)");
  }

  // Readers currently matched.
  int matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  uint64_t failed_writes() const { return failed_writes_.load(); }
  eprosima::fastdds::dds::DataWriter* dds() const { return writer_; }

 private:
  Writer(std::shared_ptr<Participant> participant, eprosima::fastdds::dds::DataWriter* writer,
         std::string topic_name)
      : participant_(std::move(participant)), writer_(writer), topic_name_(std::move(topic_name)) {}
  std::shared_ptr<Participant> participant_;
  eprosima::fastdds::dds::DataWriter* writer_;
  std::string topic_name_;
  std::atomic<uint64_t> failed_writes_{0};
};

template <class PubSubType>
class Reader {
 public:
  using Message = typename PubSubType::type;

  // `best_effort`: the profile's QoS but best-effort reliability, for a reader that only
  // watches (a reliable writer never waits for it, nor for it to die when it is stopped).
  static Result<std::unique_ptr<Reader>> create(std::shared_ptr<Participant> participant,
                                                const std::string& topic_name,
                                                const std::string& profile,
                                                bool best_effort = false) {
    auto topic = participant->topic(topic_name,
                                    eprosima::fastdds::dds::TypeSupport(new PubSubType()));
    if (!topic) return std::unexpected(topic.error());
    std::unique_ptr<Reader> reader(new Reader(participant));
    eprosima::fastdds::dds::Subscriber* subscriber = participant->subscriber();
    const auto mask = eprosima::fastdds::dds::StatusMask::data_available();
    eprosima::fastdds::dds::DataReaderQos qos;
    if (!best_effort)
      reader->reader_ =
          subscriber->create_datareader_with_profile(*topic, profile, &reader->listener_, mask);
    else if (subscriber->get_datareader_qos_from_profile(profile, qos) ==
             ReturnCode_t::RETCODE_OK) {
      qos.reliability().kind = eprosima::fastdds::dds::BEST_EFFORT_RELIABILITY_QOS;
      reader->reader_ = subscriber->create_datareader(*topic, qos, &reader->listener_, mask);
    }
    if (reader->reader_ == nullptr)
      return fail("cannot create a reader on " + topic_name + " with QoS profile '" + profile + "' (" +
                  participant->entity_failure_hint() + ")");
    return reader;
  }
  ~Reader() {
    reader_->set_listener(nullptr);
    participant_->subscriber()->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Takes up to `max` waiting messages (valid data only) and appends them to `out`.
  size_t take(std::vector<Message>& out, size_t max = SIZE_MAX) {
    size_t taken = 0;
    Message message;
    eprosima::fastdds::dds::SampleInfo info;
    while (taken < max && reader_->take_next_sample(&message, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      out.push_back(std::move(message));
      message = Message();
      ++taken;
    }
    return taken;
  }

  // Waits until data is available or the timeout passes; true if data is waiting.
  // The reader is never queried while the listener's mutex is held: Fast DDS calls
  // on_data_available with the reader's own lock taken, so the opposite order deadlocks.
  bool wait(std::chrono::milliseconds timeout) {
    if (reader_->get_unread_count() > 0) return true;
    {
      std::unique_lock lock(listener_.mutex);
      listener_.cv.wait_for(lock, timeout, [&] { return listener_.pending; });
      listener_.pending = false;
    }
    return reader_->get_unread_count() > 0;
  }

  int matched() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }
  eprosima::fastdds::dds::DataReader* dds() const { return reader_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataReaderListener {
    void on_data_available(eprosima::fastdds::dds::DataReader*) override {
      {
        std::lock_guard lock(mutex);
        pending = true;
      }
      cv.notify_all();
    }
    std::mutex mutex;
    std::condition_variable cv;
    bool pending = false;
  };
  explicit Reader(std::shared_ptr<Participant> participant)
      : participant_(std::move(participant)) {}
  std::shared_ptr<Participant> participant_;
  Listener listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace dancerl::bus
