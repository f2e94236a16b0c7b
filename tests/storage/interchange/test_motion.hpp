#pragma once
// Hand-made motions for the interchange tests (the corpus may not exist): every joint
// turns about all three axes at its own frequencies, some joints far enough to pass the
// ZXY gimbal lock and to need angles beyond 180 deg, and the pelvis travels and turns.

#include <string>

#include "core/motion/motion.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::interchange::testing {

// `frames` frames at `fps`; `seed` changes phases and frequencies.
motion::Motion varied_motion(int frames, double fps = 30.0, int seed = 1);

// A fresh empty folder under the build tree for one test.
std::string temp_dir(const std::string& name);

// Largest distance (m) between the joint positions of two motions of equal length, on the
// default 1.70 m skeleton.
double max_joint_error_m(const motion::Motion& a, const motion::Motion& b);

// Runs a shell command, returning its exit code and what it printed (stdout and stderr).
using Run = dancerl::testing::CommandResult;
Run run(const std::string& command);

// The dancerl executable under test.
using dancerl::testing::dancerl_exe;

}  // namespace dancerl::interchange::testing
