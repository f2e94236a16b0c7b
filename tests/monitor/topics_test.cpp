// monitor/topics and the two commands as a user runs them: `dancerl topics` reads the QoS
// from the profiles in force (a changed $DANCERL_PROFILES shows), and bad flags give errors.

#include "monitor/topics.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "idl/bus/bus.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::monitor {
namespace {

const TopicQos& find(const std::vector<TopicQos>& topics, const std::string& name) {
  for (const TopicQos& t : topics)
    if (t.spec.topic == name) return t;
  ADD_FAILURE() << "no topic " << name;
  return topics.front();
}

TEST(Topics, QosOfTheBuiltInProfiles) {
  auto topics = describe_topics();
  ASSERT_TRUE(topics.has_value()) << topics.error().message;
  ASSERT_EQ(topics->size(), 10u);  // 6 of fine-tuning and status, 4 of the policy job
  const TopicQos& status = find(*topics, "dancerl/status");
  EXPECT_EQ(status.spec.type, "dancerl::msg::Status");
  EXPECT_EQ(status.writer.reliability, "BEST_EFFORT");
  EXPECT_DOUBLE_EQ(status.writer.lease_s, 5.0);
  EXPECT_DOUBLE_EQ(status.writer.announcement_s, 1.0);
  EXPECT_EQ(status.reader.depth, 64);
  const TopicQos& trajectories = find(*topics, "dancerl/trajectories");
  EXPECT_EQ(trajectories.spec.type, "dancerl::msg::Trajectory");
  EXPECT_EQ(trajectories.writer.reliability, "RELIABLE");
  EXPECT_DOUBLE_EQ(trajectories.writer.max_blocking_s, 2.0);
  EXPECT_EQ(trajectories.writer.history, "KEEP_ALL");
  EXPECT_EQ(trajectories.writer.max_samples, 32);
  EXPECT_EQ(trajectories.writer.publish_mode, "ASYNCHRONOUS");
  EXPECT_EQ(trajectories.writer.memory_policy, "DYNAMIC_REUSABLE");
  EXPECT_TRUE(std::isinf(trajectories.writer.lease_s));
  const TopicQos& iterations = find(*topics, "dancerl/iterations");
  EXPECT_EQ(iterations.reader.durability, "TRANSIENT_LOCAL");
  EXPECT_EQ(iterations.reader.history, "KEEP_LAST");
  EXPECT_EQ(iterations.reader.depth, 16);
  EXPECT_EQ(find(*topics, "dancerl/weights").writer.depth, 1);
  EXPECT_EQ(find(*topics, "dancerl/progress").writer.durability, "VOLATILE");
}

// Every profile name in the table is one the built-in XML defines (what the roles pass).
TEST(Topics, EveryProfileIsInTheBuiltInXml) {
  const std::string& xml = bus::embedded_profiles();
  for (const TopicSpec& s : topic_specs()) {
    EXPECT_NE(xml.find("profile_name=\"" + s.writer_profile + "\""), std::string::npos)
        << s.writer_profile;
    EXPECT_NE(xml.find("profile_name=\"" + s.reader_profile + "\""), std::string::npos)
        << s.reader_profile;
  }
}

TEST(TopicsCommand, ShowsTheProfilesInForceNotACopy) {
  namespace fs = std::filesystem;
  const fs::path file =
      fs::temp_directory_path() / ("dancerl_topics_" + std::to_string(getpid()) + ".xml");
  std::string xml = bus::embedded_profiles();
  // The iteration reader keeps 7 instead of 16.
  const std::string from = "<historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>";
  const size_t reader_at = xml.find("profile_name=\"iteration_reader\"");
  ASSERT_NE(reader_at, std::string::npos);
  const size_t at = xml.find(from, reader_at);
  ASSERT_NE(at, std::string::npos);
  xml.replace(at, from.size(), "<historyQos><kind>KEEP_LAST</kind><depth>7</depth></historyQos>");
  std::ofstream(file) << xml;
  const auto r = testing::run_dancerl("topics --json", false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  setenv("DANCERL_PROFILES", file.c_str(), 1);
  const auto changed = testing::run_dancerl("topics --json", false);
  unsetenv("DANCERL_PROFILES");
  fs::remove(file);
  ASSERT_EQ(changed.exit_code, 0) << changed.output;
  auto depth = [](const std::string& out) {
    for (const auto& t : nlohmann::json::parse(out))
      if (t["topic"] == "dancerl/iterations") return t["reader"]["depth"].get<int>();
    return -1;
  };
  EXPECT_EQ(depth(r.output), 16);
  EXPECT_EQ(depth(changed.output), 7);

  const auto text = testing::run_dancerl("topics");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("dancerl/trajectories  dancerl::msg::Trajectory"), std::string::npos)
      << text.output;
  EXPECT_NE(text.output.find("KEEP_ALL, max samples 32"), std::string::npos) << text.output;
}

TEST(TopicsCommand, BadProfilesFileIsAClearError) {
  setenv("DANCERL_PROFILES", "/nonexistent/profiles.xml", 1);
  const auto r = testing::run_dancerl("topics");
  unsetenv("DANCERL_PROFILES");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("dancerl: error: /nonexistent/profiles.xml"), std::string::npos)
      << r.output;
}

TEST(MonitorCommand, BadFlagsAreClearErrors) {
  for (const char* args :
       {"monitor --once --listen -1", "monitor --domain 999 --once", "monitor --interval 0"}) {
    const auto r = testing::run_dancerl(args);
    EXPECT_NE(r.exit_code, 0) << args << ": " << r.output;
    EXPECT_NE(r.output.find("must be in ["), std::string::npos) << args << ": " << r.output;
  }
  const auto help = testing::run_dancerl("monitor --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--listen"), std::string::npos) << help.output;
}

}  // namespace
}  // namespace dancerl::monitor
