// BVH export (layout, 600 frames for 20 s, Frame Time), export -> parse -> import round
// trips, and the parser's one-line errors with line numbers.
#include <gtest/gtest.h>

#include <sstream>

#include "core/motion/skeleton.hpp"
#include "storage/interchange/bvh_export.hpp"
#include "storage/interchange/bvh_import.hpp"
#include "storage/interchange/bvh_parse.hpp"
#include "tests/storage/interchange/test_motion.hpp"

namespace dancerl::interchange {
namespace {

using testing::max_joint_error_m;
using testing::varied_motion;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

// 1-based number of the first line containing `needle`.
int line_of(const std::vector<std::string>& lines, const std::string& needle, int from = 0) {
  for (size_t i = static_cast<size_t>(from); i < lines.size(); ++i)
    if (lines[i].find(needle) != std::string::npos) return static_cast<int>(i) + 1;
  return -1;
}

TEST(BvhExport, HierarchyChannelsAndEndSites) {
  const std::string text = bvh_text(varied_motion(10), motion::make_skeleton());
  const auto clip = parse_bvh(text, "x.bvh");
  ASSERT_TRUE(clip) << clip.error().message;
  ASSERT_EQ(clip->joints.size(), 24u);
  int end_sites = 0;
  for (const BvhJoint& j : clip->joints) {
    const int smpl =
        static_cast<int>(std::find(motion::kJointNames.begin(), motion::kJointNames.end(), j.name) -
                         motion::kJointNames.begin());
    ASSERT_LT(smpl, 24) << j.name;
    const int parent = motion::kParents[smpl];
    if (parent < 0) {
      EXPECT_EQ(j.parent, -1) << j.name;
    } else {
      ASSERT_GE(j.parent, 0) << j.name;
      EXPECT_EQ(clip->joints[j.parent].name, motion::kJointNames[parent]) << j.name;
    }
    end_sites += j.end_site.has_value();
  }
  EXPECT_EQ(end_sites, 5);  // feet, head, hands
  EXPECT_EQ(clip->channel_count, 6 + 23 * 3);
  EXPECT_EQ(channel_name(clip->joints[0].channels[3]), "Zrotation");
  EXPECT_EQ(channel_name(clip->joints[0].channels[4]), "Xrotation");
  EXPECT_EQ(channel_name(clip->joints[0].channels[5]), "Yrotation");
  // y up, metres: L_Knee hangs 0.245 * 1.70 m below L_Hip.
  for (const BvhJoint& j : clip->joints)
    if (j.name == "L_Knee") {
      EXPECT_NEAR(j.offset.y(), -0.245 * 1.70, 1e-6);
    }
  // Root OFFSET 0 and the pelvis height in the position channels.
  EXPECT_EQ(clip->joints[0].offset, Vec3::Zero());
}

TEST(BvhExport, TwentySecondsAreExactly600FramesAt30Fps) {
  const motion::Motion dance = varied_motion(600);
  ASSERT_DOUBLE_EQ(dance.duration_s(), 20.0);
  const std::string text = bvh_text(dance, motion::make_skeleton());
  const auto lines = lines_of(text);
  const int frames_line = line_of(lines, "Frames:");
  ASSERT_GT(frames_line, 0);
  EXPECT_EQ(lines[frames_line - 1], "Frames: 600");
  EXPECT_EQ(lines[frames_line], "Frame Time: 0.0333333333");
  EXPECT_EQ(static_cast<int>(lines.size()) - frames_line - 1, 600);  // one line per frame
  const auto clip = parse_bvh(text, "dance.bvh");
  ASSERT_TRUE(clip) << clip.error().message;
  EXPECT_EQ(clip->frames(), 600);
  EXPECT_NEAR(1.0 / clip->frame_time_s, 30.0, 1e-7);  // 10 decimals: 30.00000003
}

TEST(BvhRoundTrip, JointPositionsWithin1MmFramesAndFpsExact) {
  const motion::Motion original = varied_motion(240, 30.0, 3);
  for (const BvhUnits units : {BvhUnits::kMetres, BvhUnits::kCentimetres}) {
    const std::string text = bvh_text(original, motion::make_skeleton(), {.units = units});
    const auto clip = parse_bvh(text, "rt.bvh");
    ASSERT_TRUE(clip) << clip.error().message;
    const auto imported = import_bvh_clip(*clip, "rt.bvh");
    ASSERT_TRUE(imported) << imported.error().message;
    EXPECT_EQ(imported->naming, "SMPL");
    EXPECT_EQ(imported->unit, units == BvhUnits::kMetres ? "m" : "cm");
    EXPECT_EQ(imported->motion.frames(), original.frames());
    EXPECT_EQ(imported->motion.fps, 30.0);
    EXPECT_EQ(imported->source_fps, 30.0);
    const double error_m = max_joint_error_m(original, imported->motion);
    std::printf(
        "BVH round trip (%s): max joint position error %.6f mm over %d frames x 24 joints\n",
        units == BvhUnits::kMetres ? "m" : "cm", error_m * 1e3, original.frames());
    EXPECT_LT(error_m, 1e-3);
    EXPECT_LT(error_m, 1e-5);  // in fact limited by the 6 printed decimals
    for (const std::string& w : imported->warnings) ADD_FAILURE() << "unexpected warning: " << w;
  }
}

TEST(BvhRoundTrip, OtherFrameRatesAreResampledTo30) {
  // A 60 fps clip of 121 frames (2 s) comes back as 61 frames at 30 fps: frame k of the
  // import is frame 2k of the source.
  const motion::Motion at_60 = varied_motion(121, 60.0);
  const auto clip = parse_bvh(bvh_text(at_60, motion::make_skeleton()), "60.bvh");
  ASSERT_TRUE(clip);
  const auto imported = import_bvh_clip(*clip, "60.bvh");
  ASSERT_TRUE(imported) << imported.error().message;
  EXPECT_EQ(imported->source_fps, 60.0);
  EXPECT_EQ(imported->motion.fps, 30.0);
  ASSERT_EQ(imported->motion.frames(), 61);
  motion::Motion every_other = motion::resample(at_60, 30.0);
  EXPECT_LT(max_joint_error_m(every_other, imported->motion), 1e-5);
}

// ---- Errors: one line, the file and the line number. --------------------------------

class BvhErrors : public ::testing::Test {
 protected:
  void SetUp() override { lines_ = lines_of(bvh_text(varied_motion(8), motion::make_skeleton())); }
  std::string error_of(const std::vector<std::string>& lines) {
    const auto clip = parse_bvh(join(lines), "bad.bvh");
    if (!clip) return clip.error().message;
    const auto imported = import_bvh_clip(*clip, "bad.bvh");
    return imported ? std::string() : imported.error().message;
  }
  std::vector<std::string> lines_;
};

TEST_F(BvhErrors, MissingChannel) {
  const int knee = line_of(lines_, "JOINT L_Knee");
  const int channels = line_of(lines_, "CHANNELS", knee);
  lines_[channels - 1] = "\t\t\tCHANNELS 3 Zrotation Xrotation";
  const std::string e = error_of(lines_);
  EXPECT_EQ(e, "bad.bvh:" + std::to_string(channels) +
                   ": joint 'L_Knee' declares 3 channels but channel 3 is missing or unknown "
                   "('JOINT'; expected Xposition..Zrotation)");
}

TEST_F(BvhErrors, JointWithoutChannelsLine) {
  const int knee = line_of(lines_, "JOINT L_Knee");
  lines_.erase(lines_.begin() + line_of(lines_, "CHANNELS", knee) - 1);
  EXPECT_EQ(error_of(lines_), "bad.bvh:" + std::to_string(line_of(lines_, "JOINT L_Ankle")) +
                                  ": joint 'L_Knee' has no CHANNELS before its children");
}

TEST_F(BvhErrors, HierarchyThatDoesNotMap) {
  const int knee = line_of(lines_, "JOINT L_Knee");
  lines_[knee - 1] = "\t\tJOINT Shin";
  const std::string e = error_of(lines_);
  EXPECT_TRUE(
      e.starts_with("bad.bvh:2: the hierarchy does not map to SMPL-24: no joint for L_Knee"))
      << e;

  // Knee and ankle swapped: the ankle is then above the knee.
  lines_[knee - 1] = "\t\tJOINT L_Ankle";
  lines_[line_of(lines_, "JOINT L_Ankle", knee) - 1] = "\t\t\tJOINT L_Knee";
  EXPECT_EQ(error_of(lines_),
            "bad.bvh:" + std::to_string(knee) +
                ": the hierarchy does not map to SMPL-24: joint 'L_Ankle' (L_Ankle) "
                "is not below 'L_Knee' (L_Knee)");
}

TEST_F(BvhErrors, NonNumericFrameValue) {
  const int first = line_of(lines_, "Frame Time:") + 1;
  std::string& frame5 = lines_[first + 5 - 1];
  frame5.replace(frame5.find(' ') + 1, 0, "abc ");
  frame5.erase(frame5.rfind(' '));  // keep the count
  EXPECT_EQ(error_of(lines_), "bad.bvh:" + std::to_string(first + 5) +
                                  ": frame 5: value 2 'abc' is not a finite number");
}

TEST_F(BvhErrors, ShortAndLongFrameLines) {
  const int first = line_of(lines_, "Frame Time:") + 1;
  std::string& frame3 = lines_[first + 3 - 1];
  const std::string saved = frame3;
  frame3.erase(frame3.rfind(' '));
  EXPECT_EQ(error_of(lines_), "bad.bvh:" + std::to_string(first + 3) +
                                  ": frame 3 has 74 values, the hierarchy declares 75 channels");
  frame3 = saved + " 1.0";
  EXPECT_EQ(error_of(lines_), "bad.bvh:" + std::to_string(first + 3) +
                                  ": frame 3 has 76 values, the hierarchy declares 75 channels");
}

TEST_F(BvhErrors, FrameCountAndHeader) {
  std::vector<std::string> fewer = lines_;
  fewer.pop_back();
  EXPECT_EQ(error_of(fewer), "bad.bvh:" + std::to_string(static_cast<int>(fewer.size())) +
                                 ": the file ends after 7 of 8 frames (Frames: says 8)");
  std::vector<std::string> bad_time = lines_;
  const int time = line_of(bad_time, "Frame Time:");
  bad_time[time - 1] = "Frame Time: -1";
  EXPECT_EQ(error_of(bad_time), "bad.bvh:" + std::to_string(time) +
                                    ": Frame Time: '-1' is not a positive number of seconds");
  std::vector<std::string> bad_offset = lines_;
  const int offset = line_of(bad_offset, "OFFSET", line_of(bad_offset, "JOINT Spine1"));
  bad_offset[offset - 1] = "\t\tOFFSET 0 0.1 x";
  EXPECT_EQ(error_of(bad_offset),
            "bad.bvh:" + std::to_string(offset) + ": OFFSET value 'x' is not a finite number");
  EXPECT_EQ(error_of({"HIERARCHY", "JOINT Hips"}), "bad.bvh:2: expected ROOT, found 'JOINT'");
  EXPECT_EQ(error_of({}), "bad.bvh:1: unexpected end of file, expected HIERARCHY");
  // A binary file: the token is shown printable and short.
  EXPECT_EQ(error_of({std::string("glTF\x02\x01") + std::string(40, 'a')}),
            "bad.bvh:1: expected HIERARCHY, found 'glTF??" + std::string(26, 'a') + "...'");
}

}  // namespace
}  // namespace dancerl::interchange
