// A message through real Fast DDS participants, and the errors of the Bus.

#include "idl/bus/bus.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <thread>

#include "idl/rl.h"
#include "idl/rlPubSubTypes.h"
#include "idl/status.h"
#include "idl/statusPubSubTypes.h"

namespace dancerl::bus {
namespace {

using StatusType = dancerl::msg::StatusPubSubType;

// A domain of its own per test process, so parallel test runs do not hear each other.
int private_domain() { return 100 + static_cast<int>(::getpid() % 100); }

template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds limit = std::chrono::seconds(10)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

TEST(Bus, StatusMessageTravelsBetweenTwoParticipants) {
  auto sender = Participant::create({.domain = private_domain(), .name = "test-sender"});
  auto receiver = Participant::create({.domain = private_domain(), .name = "test-receiver"});
  ASSERT_TRUE(sender) << sender.error().message;
  ASSERT_TRUE(receiver) << receiver.error().message;

  auto writer = Writer<StatusType>::create(*sender, "dancerl/status", "status_writer");
  auto reader = Reader<StatusType>::create(*receiver, "dancerl/status", "status_reader");
  ASSERT_TRUE(writer) << writer.error().message;
  ASSERT_TRUE(reader) << reader.error().message;
  ASSERT_TRUE(eventually([&] { return (*writer)->matched() == 1 && (*reader)->matched() == 1; }))
      << "the participants did not discover each other";

  dancerl::msg::Status sent;
  sent.run_id("run-42");
  sent.role("actor");
  sent.host("testhost");
  sent.pid(1234);
  sent.weights_version(7);
  sent.state("sampling");

  // Best effort: resend until one arrives.
  std::vector<dancerl::msg::Status> received;
  ASSERT_TRUE(eventually([&] {
    sent.seq(sent.seq() + 1);
    EXPECT_TRUE((*writer)->write(sent));
    (*reader)->wait(std::chrono::milliseconds(50));
    (*reader)->take(received);
    return !received.empty();
  }));
  const auto& got = received.front();
  EXPECT_EQ(got.run_id(), "run-42");
  EXPECT_EQ(got.role(), "actor");
  EXPECT_EQ(got.host(), "testhost");
  EXPECT_EQ(got.pid(), 1234u);
  EXPECT_EQ(got.weights_version(), 7);
  EXPECT_EQ(got.state(), "sampling");
  EXPECT_GE(got.seq(), 1u);
}

TEST(Bus, UnknownQosProfileIsNamedInTheError) {
  auto participant = Participant::create({.domain = private_domain()});
  ASSERT_TRUE(participant) << participant.error().message;
  auto writer = Writer<StatusType>::create(*participant, "dancerl/status", "no_such_profile");
  ASSERT_FALSE(writer);
  EXPECT_NE(writer.error().message.find("no_such_profile"), std::string::npos);
}

TEST(Bus, SameTopicTwiceIsOneTopic) {
  auto participant = Participant::create({.domain = private_domain()});
  ASSERT_TRUE(participant) << participant.error().message;
  auto first = (*participant)->topic("dancerl/status",
                                     eprosima::fastdds::dds::TypeSupport(new StatusType()));
  ASSERT_TRUE(first) << first.error().message;
  auto again = (*participant)->topic("dancerl/status",
                                     eprosima::fastdds::dds::TypeSupport(new StatusType()));
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(*first, *again);
}

TEST(Bus, DomainOutOfRangeIsAnError) {
  auto participant = Participant::create({.domain = 999});
  ASSERT_FALSE(participant);
  EXPECT_NE(participant.error().message.find("999"), std::string::npos);
}

TEST(Bus, EmbeddedProfilesNameTheStatusProfiles) {
  EXPECT_NE(embedded_profiles().find("status_writer"), std::string::npos);
  EXPECT_NE(embedded_profiles().find("status_reader"), std::string::npos);
}

// The iteration record's writer repairs a lost record within 0.5 s (Fast DDS's default is
// 3 s, longer than the learner waits for an acknowledgment): the profile's <times> reach
// the writer.
TEST(Bus, IterationWriterHeartbeatsEveryHalfSecond) {
  auto participant = Participant::create({.domain = private_domain(), .name = "test-heartbeat"});
  ASSERT_TRUE(participant) << participant.error().message;
  auto writer = Writer<dancerl::msg::IterationPubSubType>::create(*participant, "dancerl/iterations",
                                                                  "iteration_writer");
  ASSERT_TRUE(writer) << writer.error().message;
  const auto& period = (*writer)->dds()->get_qos().reliable_writer_qos().times.heartbeatPeriod;
  EXPECT_EQ(period.seconds, 0);
  EXPECT_EQ(period.nanosec, 500000000u);
}

}  // namespace
}  // namespace dancerl::bus
