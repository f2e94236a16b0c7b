#include "core/common/progress.hpp"

#include <gtest/gtest.h>

#include <string>

namespace dancerl {
namespace {

// What a progress line prints on stderr (not a terminal under ctest).
template <typename F>
std::string printed(F&& f) {
  ::testing::internal::CaptureStderr();
  f();
  return ::testing::internal::GetCapturedStderr();
}

TEST(Progress, FinishedWorkEndsAtItsTotal) {
  const std::string out = printed([] {
    Progress p("work", 10, 3600.0);
    p.update(4);
    p.finish("done");
  });
  EXPECT_NE(out.find("work 10/10 (100.0%)"), std::string::npos) << out;
  EXPECT_NE(out.find("done"), std::string::npos) << out;
}

// Work stopped early (Ctrl-C) ends at the last count reported, not at its total.
TEST(Progress, StoppedWorkEndsWhereItStopped) {
  const std::string out = printed([] {
    Progress p("policy", 100000, 3600.0);
    p.update(303);
    p.stop("stopped");
  });
  EXPECT_NE(out.find("policy 303/100000 (0.3%)"), std::string::npos) << out;
  EXPECT_EQ(out.find("100000/100000"), std::string::npos) << out;
  EXPECT_NE(out.find("elapsed"), std::string::npos) << out;
}

}  // namespace
}  // namespace dancerl
