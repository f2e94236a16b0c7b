// The .glb: its container and JSON checked here, then read by glb_reader.py (an
// independent reader written from the glTF 2.0 specification, standard-library Python)
// whose joint positions must match our forward kinematics.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/common/binary_io.hpp"
#include "core/motion/fk.hpp"
#include "storage/interchange/axes.hpp"
#include "storage/interchange/gltf_export.hpp"
#include "tests/storage/interchange/test_motion.hpp"

namespace dancerl::interchange {
namespace {

uint32_t u32_at(const std::vector<std::byte>& b, size_t offset) {
  uint32_t v;
  std::memcpy(&v, b.data() + offset, 4);
  return v;
}

nlohmann::json json_chunk(const std::vector<std::byte>& glb) {
  const uint32_t length = u32_at(glb, 12);
  return nlohmann::json::parse(reinterpret_cast<const char*>(glb.data() + 20),
                               reinterpret_cast<const char*>(glb.data() + 20 + length));
}

TEST(GlbExport, ContainerChunksAndAlignment) {
  const motion::Motion m = testing::varied_motion(45);
  const std::vector<std::byte> glb = glb_bytes(m, motion::make_skeleton(), {.music_file = "x.wav"});
  ASSERT_GT(glb.size(), 28u);
  EXPECT_EQ(u32_at(glb, 0), 0x46546C67u);  // "glTF"
  EXPECT_EQ(u32_at(glb, 4), 2u);
  EXPECT_EQ(u32_at(glb, 8), glb.size());
  const uint32_t json_length = u32_at(glb, 12);
  EXPECT_EQ(u32_at(glb, 16), 0x4E4F534Au);  // "JSON"
  EXPECT_EQ(json_length % 4, 0u);
  const size_t bin = 20 + json_length;
  const uint32_t bin_length = u32_at(glb, bin);
  EXPECT_EQ(u32_at(glb, bin + 4), 0x004E4942u);  // "BIN\0"
  EXPECT_EQ(bin_length % 4, 0u);
  EXPECT_EQ(bin + 8 + bin_length, glb.size());
  const nlohmann::json j = json_chunk(glb);
  EXPECT_EQ(j["asset"]["version"], "2.0");
  EXPECT_EQ(j["asset"]["extras"]["music"], "x.wav");
  EXPECT_EQ(j["buffers"][0]["byteLength"], bin_length);
  for (const auto& view : j["bufferViews"]) EXPECT_EQ(view["byteOffset"].get<int>() % 4, 0);
  EXPECT_EQ(j["nodes"].size(), 25u);  // 24 joints and the mesh node
  EXPECT_EQ(j["skins"][0]["joints"].size(), 24u);
  const auto& animation = j["animations"][0];
  EXPECT_EQ(animation["channels"].size(), 25u);  // pelvis translation + 24 rotations
  EXPECT_EQ(animation["extras"]["fps"], 30.0);
  EXPECT_EQ(animation["extras"]["frames"], 45);
  const auto& input = j["accessors"][animation["samplers"][0]["input"].get<int>()];
  EXPECT_EQ(input["count"], 45);
  EXPECT_EQ(input["min"][0], 0.0);
  EXPECT_EQ(input["max"][0].get<double>(), static_cast<double>(static_cast<float>(44 / 30.0)));
}

TEST(GlbExport, JointedSkeletonWithoutMesh) {
  const std::vector<std::byte> glb =
      glb_bytes(testing::varied_motion(3), motion::make_skeleton(), {.mesh = false});
  const nlohmann::json j = json_chunk(glb);
  EXPECT_EQ(j["nodes"].size(), 24u);
  EXPECT_FALSE(j.contains("skins"));
  EXPECT_FALSE(j.contains("meshes"));
}

struct ReaderOutput {
  std::map<std::string, std::string> fields;         // first word -> the rest of the line
  std::map<std::string, Eigen::Vector3d> positions;  // joint -> world position, y up
};

ReaderOutput parse_reader(const std::string& text) {
  ReaderOutput out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "position") {
      std::string name;
      Eigen::Vector3d p;
      words >> name >> p.x() >> p.y() >> p.z();
      out.positions[name] = p;
    } else {
      std::string rest;
      std::getline(words, rest);
      out.fields[key] = rest.empty() ? rest : rest.substr(1);
    }
  }
  return out;
}

std::string reader_command(const std::string& glb, int frame) {
  return "/usr/bin/python3 " DANCERL_SOURCE_DIR "/tests/storage/interchange/glb_reader.py " + glb +
         " --frame " + std::to_string(frame);
}

TEST(GlbPythonReader, ReadsSkeletonFramesDurationAndPositions) {
  if (!std::ifstream("/usr/bin/python3")) GTEST_SKIP() << "/usr/bin/python3 is missing";
  const std::string dir = testing::temp_dir("glb_python");
  const motion::Motion m = testing::varied_motion(600, 30.0, 2);  // 20 s
  const std::string path = dir + "/dance.glb";
  ASSERT_TRUE(write_glb(path, m, motion::make_skeleton()));
  const motion::Kinematics k = motion::forward_kinematics(m, motion::make_skeleton());
  double worst_m = 0;
  for (const int frame : {0, 137, 599}) {
    const testing::Run r = testing::run(reader_command(path, frame));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const ReaderOutput out = parse_reader(r.output);
    if (frame == 0)
      std::printf("glb_reader.py says:\n%s", r.output.substr(0, r.output.find("frame 0")).c_str());
    std::string names;
    for (const auto& n : motion::kJointNames) names += (names.empty() ? "" : ",") + std::string(n);
    EXPECT_EQ(out.fields.at("joints"), "24 " + names);
    EXPECT_EQ(out.fields.at("parents"),
              "-1,0,0,0,1,2,3,4,5,6,7,8,9,9,9,12,13,14,16,17,18,19,20,21");
    EXPECT_EQ(out.fields.at("frames"), "600");
    EXPECT_EQ(out.fields.at("fps"), "30");
    EXPECT_EQ(out.fields.at("duration_s"), "19.966667");  // (600 - 1) / 30: the last key's time
    EXPECT_EQ(out.fields.at("animation"), "dance channels 25 translation 1 rotation 24");
    ASSERT_EQ(out.positions.size(), 24u);
    for (int j = 0; j < motion::kNumJoints; ++j) {
      const Eigen::Vector3d expected = to_y_up(k.position(frame, j));
      const double error =
          (out.positions.at(std::string(motion::kJointNames[j])) - expected).norm();
      worst_m = std::max(worst_m, error);
    }
  }
  std::printf("glb_reader.py FK vs ours: max joint position error %.4f mm (float32 keys)\n",
              worst_m * 1e3);
  EXPECT_LT(worst_m, 1e-4);
}

TEST(GlbPythonReader, RejectsACorruptFile) {
  if (!std::ifstream("/usr/bin/python3")) GTEST_SKIP() << "/usr/bin/python3 is missing";
  const std::string dir = testing::temp_dir("glb_corrupt");
  std::vector<std::byte> glb = glb_bytes(testing::varied_motion(10), motion::make_skeleton());
  glb.resize(glb.size() - 8);  // truncated: the header's length no longer matches
  ASSERT_TRUE(write_file_atomic(dir + "/cut.glb", glb));
  const testing::Run r = testing::run(reader_command(dir + "/cut.glb", 0));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("header length"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace dancerl::interchange
