// Runs the real `dancerl motion info|import` and checks output and exit codes.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <numbers>

#include "core/common/binary_io.hpp"
#include "core/motion/motion_file.hpp"
#include "core/motion/npy.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::motion {
namespace {

namespace fs = std::filesystem;

using dancerl::testing::SplitResult;

class MotionCommands : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dancerl_motion_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // stdout and stderr apart: the errors are checked to be one line on stderr, stdout empty.
  SplitResult run(const std::string& args) {
    return dancerl::testing::run_dancerl_split(args, dir_);
  }
  // A 1 s clip at 60 fps walking 1.2 m along +x, upright in AMASS's z-up convention.
  std::string amass_npz() {
    const int n = 61;
    std::vector<double> poses(n * 72, 0.0), trans(n * 3, 0.0);
    for (int f = 0; f < n; ++f) {
      poses[static_cast<size_t>(f * 72)] = std::numbers::pi / 2;
      trans[static_cast<size_t>(f * 3)] = 0.02 * f;
      trans[static_cast<size_t>(f * 3 + 2)] = 1.0;
    }
    const double fps = 60.0;
    const std::string p = path("walk.npz");
    EXPECT_TRUE(write_npz(p, {{"poses", make_npy({n, 72}, poses)},
                              {"trans", make_npy({n, 3}, trans)},
                              {"mocap_framerate", make_npy({}, std::span<const double>(&fps, 1))}})
                    .has_value());
    return p;
  }

  fs::path dir_;
};

TEST_F(MotionCommands, ImportThenInfo) {
  const std::string npz = amass_npz();
  const SplitResult imp = run("motion import '" + npz + "' --out '" + path("walk.motion") + "'");
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  EXPECT_NE(imp.out.find("31 frames at 30 fps"), std::string::npos) << imp.out;
  const auto m = read_motion(path("walk.motion"));
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->root_position(0, 2), 0.901, 1e-9);  // grounded for the 1.70 m body

  const SplitResult info = run("motion info '" + path("walk.motion") + "' --json");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("\"frames\": 31"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("\"duration_s\": 1.03333"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("\"root_travel_m\": 1.2,"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("\"checksum_ok\": true"), std::string::npos);
  const SplitResult text = run("motion info '" + path("walk.motion") + "'");
  EXPECT_NE(text.out.find("root travel   1.200 m"), std::string::npos) << text.out;
}

TEST_F(MotionCommands, CorruptMotionIsOneLineAndExitOne) {
  const std::string npz = amass_npz();
  ASSERT_EQ(run("motion import '" + npz + "' --out '" + path("w.motion") + "'").exit_code, 0);
  auto bytes = *read_file_bytes(path("w.motion"));
  bytes[200] ^= std::byte{0x40};
  ASSERT_TRUE(write_file_atomic(path("w.motion"), bytes).has_value());
  const SplitResult r = run("motion info '" + path("w.motion") + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err,
            "dancerl: error: " + path("w.motion") + ": bad checksum (the file is corrupt)\n");
  EXPECT_TRUE(r.out.empty());
}

TEST_F(MotionCommands, BadNpzNamesTheKey) {
  const std::vector<double> poses(2 * 70, 0.0);
  ASSERT_TRUE(write_npz(path("bad.npz"), {{"poses", make_npy({2, 70}, poses)}}).has_value());
  const SplitResult r =
      run("motion import '" + path("bad.npz") + "' --out '" + path("x.motion") + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "dancerl: error: " + path("bad.npz") + ": missing key 'trans'\n");
  EXPECT_FALSE(fs::exists(path("x.motion")));
  const SplitResult missing = run("motion info '" + path("nothing.motion") + "'");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find(path("nothing.motion") + ": cannot open"), std::string::npos);
}

TEST_F(MotionCommands, BadFlagIsRejected) {
  const SplitResult r = run("motion import x.npz --out y.motion --up x");
  EXPECT_NE(r.exit_code, 0);
}

}  // namespace
}  // namespace dancerl::motion
