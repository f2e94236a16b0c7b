#include "storage/interchange/gltf_export.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <span>

#include "core/common/binary_io.hpp"
#include "core/motion/rotation.hpp"
#include "storage/interchange/axes.hpp"
#include "storage/interchange/bvh_export.hpp"

namespace dancerl::interchange {
namespace {

using Json = nlohmann::ordered_json;
using motion::kNumJoints;
using motion::kParents;

// glTF enums.
constexpr int kFloat = 5126, kUnsignedShort = 5123, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr uint32_t kGlbMagic = 0x46546C67;   // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"

// One binary buffer; every view starts 4-byte aligned (the spec requires an accessor's
// offset to be a multiple of its component size, 4 at most here).
class BufferBuilder {
 public:
  explicit BufferBuilder(Json& gltf) : gltf_(gltf) {
    gltf_["bufferViews"] = Json::array();
    gltf_["accessors"] = Json::array();
  }

  // Adds a view holding `values` and an accessor over it; returns the accessor index.
  template <class T>
  int add(std::span<const T> values, int component_type, const char* type, int count,
          int target = 0, Json min = nullptr, Json max = nullptr) {
    while (bytes_.size() % 4 != 0) bytes_.push_back(std::byte{0});
    const size_t offset = bytes_.size();
    const auto raw = std::as_bytes(values);
    bytes_.insert(bytes_.end(), raw.begin(), raw.end());
    Json view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", raw.size()}};
    if (target != 0) view["target"] = target;
    gltf_["bufferViews"].push_back(view);
    Json accessor = {{"bufferView", gltf_["bufferViews"].size() - 1},
                     {"componentType", component_type},
                     {"count", count},
                     {"type", type}};
    if (!min.is_null()) accessor["min"] = min;
    if (!max.is_null()) accessor["max"] = max;
    gltf_["accessors"].push_back(accessor);
    return static_cast<int>(gltf_["accessors"].size() - 1);
  }

  std::vector<std::byte>& bytes() { return bytes_; }

 private:
  Json& gltf_;
  std::vector<std::byte> bytes_;
};

struct MeshData {
  std::vector<float> positions, normals, weights;  // (vertices x 3), (x 3), (x 4)
  std::vector<uint16_t> joints;                    // (vertices x 4)
  std::vector<uint32_t> indices;                   // (triangles x 3)
  int vertices() const { return static_cast<int>(positions.size() / 3); }
};

// A box around the segment a -> b (y up, m) of half-width r, every vertex bound to `joint`
// with weight 1. Faces wind counter-clockwise seen from outside (glTF's front faces).
void add_box(MeshData& mesh, const Vec3& a, const Vec3& b, double r, int joint) {
  const Vec3 axis = b - a;
  const double length = axis.norm();
  if (length < 1e-6) return;
  const Vec3 u = axis / length;
  const Vec3 helper = std::abs(u.y()) < 0.9 ? Vec3::UnitY() : Vec3::UnitX();
  const Vec3 v = u.cross(helper).normalized();
  const Vec3 w = u.cross(v);
  // Centre and the three half-extent axes of the box (slightly past both joints).
  const Vec3 centre = 0.5 * (a + b);
  const std::array<Vec3, 3> half = {0.5 * length * u + 0.3 * r * u, r * v, r * w};
  for (int axis_index = 0; axis_index < 3; ++axis_index)
    for (const double sign : {1.0, -1.0}) {
      const Vec3 n = sign * half[axis_index].normalized();
      const Vec3 p = half[(axis_index + 1) % 3], q = half[(axis_index + 2) % 3];
      const Vec3 face = centre + sign * half[axis_index];
      // Corners face + (+-p) + (+-q) in an order whose winding follows n.
      std::array<Vec3, 4> corners = {face - p - q, face + p - q, face + p + q, face - p + q};
      if ((corners[1] - corners[0]).cross(corners[2] - corners[0]).dot(n) < 0)
        std::swap(corners[1], corners[3]);
      const auto base = static_cast<uint32_t>(mesh.vertices());
      for (const Vec3& c : corners) {
        for (int k = 0; k < 3; ++k) {
          mesh.positions.push_back(static_cast<float>(c[k]));
          mesh.normals.push_back(static_cast<float>(n[k]));
        }
        mesh.joints.insert(mesh.joints.end(), {static_cast<uint16_t>(joint), 0, 0, 0});
        mesh.weights.insert(mesh.weights.end(), {1.0f, 0.0f, 0.0f, 0.0f});
      }
      mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
}

// Bones as boxes: parent -> joint skinned to the parent (the bone moves with it), and the
// leaves' end segments (toes, head, fingers) skinned to the leaf.
MeshData body_mesh(const motion::Skeleton& skeleton, const std::vector<Vec3>& rest) {
  MeshData mesh;
  const double h = skeleton.height_m;
  const auto half_width = [h](int joint) {
    switch (joint) {
      case motion::kPelvis:
      case motion::kSpine1:
      case motion::kSpine2:
      case motion::kSpine3:
        return 0.055 * h;  // torso
      case motion::kLeftHip:
      case motion::kRightHip:
        return 0.035 * h;  // thighs
      case motion::kLeftKnee:
      case motion::kRightKnee:
        return 0.025 * h;  // shanks
      case motion::kHead:
        return 0.055 * h;
      default:
        return 0.018 * h;  // arms, feet, hands, neck, collars
    }
  };
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = kParents[j];
    // The pelvis's short hip segments are covered by its torso box (pelvis -> Spine1).
    if (p == motion::kPelvis && j != motion::kSpine1) continue;
    add_box(mesh, rest[p], rest[j], half_width(p), p);
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const Vec3 end = to_y_up(leaf_end_offset(skeleton, j));
    if (end.norm() > 0) add_box(mesh, rest[j], rest[j] + end, half_width(j), j);
  }
  return mesh;
}

Json vec_json(const Vec3& v) {
  return Json::array({v.x(), v.y(), v.z()});
}

}  // namespace

std::vector<std::byte> glb_bytes(const motion::Motion& motion, const motion::Skeleton& skeleton,
                                 const GltfExportOptions& options) {
  const int n = motion.frames();
  Json gltf;
  gltf["asset"] = {{"version", "2.0"}, {"generator", "dancerl interchange"}};
  if (!options.music_file.empty())
    gltf["asset"]["extras"] = {
        {"music", options.music_file},
        {"note", "glTF has no standard audio; the music is this file beside the .glb"}};
  BufferBuilder buffer(gltf);

  // Rest pose, y up: joint j's node translation is its offset, the pelvis's its height.
  std::vector<Vec3> rest(kNumJoints);
  Json nodes = Json::array();
  for (int j = 0; j < kNumJoints; ++j) {
    const Vec3 offset = to_y_up(skeleton.offsets.row(j).transpose());
    rest[j] = j == 0 ? offset : Vec3(rest[kParents[j]] + offset);
    Json node = {{"name", std::string(motion::kJointNames[j])}, {"translation", vec_json(offset)}};
    Json children = Json::array();
    for (int c = 0; c < kNumJoints; ++c)
      if (kParents[c] == j) children.push_back(c);
    if (!children.empty()) node["children"] = children;
    nodes.push_back(node);
  }
  Json scene_nodes = Json::array({0});

  if (options.mesh) {
    const MeshData mesh = body_mesh(skeleton, rest);
    const int vertices = mesh.vertices();
    Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
    for (int v = 0; v < vertices; ++v)
      for (int k = 0; k < 3; ++k) {
        const double x = mesh.positions[static_cast<size_t>(3 * v + k)];
        lo[k] = std::min(lo[k], x);
        hi[k] = std::max(hi[k], x);
      }
    const int position = buffer.add(std::span<const float>(mesh.positions), kFloat, "VEC3",
                                    vertices, kArrayBuffer, vec_json(lo), vec_json(hi));
    const int normal =
        buffer.add(std::span<const float>(mesh.normals), kFloat, "VEC3", vertices, kArrayBuffer);
    const int joints = buffer.add(std::span<const uint16_t>(mesh.joints), kUnsignedShort, "VEC4",
                                  vertices, kArrayBuffer);
    const int weights =
        buffer.add(std::span<const float>(mesh.weights), kFloat, "VEC4", vertices, kArrayBuffer);
    const int indices = buffer.add(std::span<const uint32_t>(mesh.indices), kUnsignedInt, "SCALAR",
                                   static_cast<int>(mesh.indices.size()), kElementArrayBuffer);
    // Inverse bind matrices (column-major 4x4): the rest globals are pure translations.
    std::vector<float> inverse_bind;
    for (int j = 0; j < kNumJoints; ++j) {
      const std::array<float, 16> m = {1,
                                       0,
                                       0,
                                       0,
                                       0,
                                       1,
                                       0,
                                       0,
                                       0,
                                       0,
                                       1,
                                       0,
                                       static_cast<float>(-rest[j].x()),
                                       static_cast<float>(-rest[j].y()),
                                       static_cast<float>(-rest[j].z()),
                                       1};
      inverse_bind.insert(inverse_bind.end(), m.begin(), m.end());
    }
    const int ibm = buffer.add(std::span<const float>(inverse_bind), kFloat, "MAT4", kNumJoints);
    gltf["meshes"] = Json::array({{{"name", "body"},
                                   {"primitives", Json::array({{{"attributes",
                                                                 {{"POSITION", position},
                                                                  {"NORMAL", normal},
                                                                  {"JOINTS_0", joints},
                                                                  {"WEIGHTS_0", weights}}},
                                                                {"indices", indices},
                                                                {"mode", 4}}})}}});
    Json joint_list = Json::array();
    for (int j = 0; j < kNumJoints; ++j) joint_list.push_back(j);
    gltf["skins"] = Json::array({{{"name", "SMPL-24"},
                                  {"inverseBindMatrices", ibm},
                                  {"skeleton", 0},
                                  {"joints", joint_list}}});
    nodes.push_back({{"name", "body"}, {"mesh", 0}, {"skin", 0}});
    scene_nodes.push_back(kNumJoints);
  }
  gltf["nodes"] = nodes;
  gltf["scenes"] = Json::array({{{"name", "dance"}, {"nodes", scene_nodes}}});
  gltf["scene"] = 0;

  if (n > 0) {
    std::vector<float> times(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) times[static_cast<size_t>(k)] = static_cast<float>(k / motion.fps);
    const int input = buffer.add(std::span<const float>(times), kFloat, "SCALAR", n, 0,
                                 Json::array({times.front()}), Json::array({times.back()}));
    std::vector<float> translation;
    translation.reserve(static_cast<size_t>(3 * n));
    for (int f = 0; f < n; ++f) {
      const Vec3 p = to_y_up(motion.root_position.row(f).transpose());
      for (int k = 0; k < 3; ++k) translation.push_back(static_cast<float>(p[k]));
    }
    Json samplers = Json::array(), channels = Json::array();
    const int translation_out = buffer.add(std::span<const float>(translation), kFloat, "VEC3", n);
    samplers.push_back(
        {{"input", input}, {"interpolation", "LINEAR"}, {"output", translation_out}});
    channels.push_back({{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}});
    for (int j = 0; j < kNumJoints; ++j) {
      std::vector<float> quats;
      quats.reserve(static_cast<size_t>(4 * n));
      Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
      for (int f = 0; f < n; ++f) {
        Eigen::Quaterniond q = motion::matrix_to_quat(
            rotation_to_y_up(motion::axis_angle_to_matrix(motion.rotation(f, j))));
        // Same hemisphere as the previous key, so LINEAR (slerp) takes the short way.
        if (q.coeffs().dot(previous.coeffs()) < 0) q.coeffs() = -q.coeffs();
        previous = q;
        for (const double c : {q.x(), q.y(), q.z(), q.w()}) quats.push_back(static_cast<float>(c));
      }
      const int out = buffer.add(std::span<const float>(quats), kFloat, "VEC4", n);
      samplers.push_back({{"input", input}, {"interpolation", "LINEAR"}, {"output", out}});
      channels.push_back({{"sampler", j + 1}, {"target", {{"node", j}, {"path", "rotation"}}}});
    }
    gltf["animations"] = Json::array({{{"name", "dance"},
                                       {"channels", channels},
                                       {"samplers", samplers},
                                       {"extras", {{"fps", motion.fps}, {"frames", n}}}}});
  }

  std::vector<std::byte>& bin = buffer.bytes();
  while (bin.size() % 4 != 0) bin.push_back(std::byte{0});
  gltf["buffers"] = Json::array({{{"byteLength", bin.size()}}});

  std::string json = gltf.dump();
  while (json.size() % 4 != 0) json.push_back(' ');  // the JSON chunk pads with spaces
  ByteWriter out;
  out.put<uint32_t>(kGlbMagic);
  out.put<uint32_t>(2);
  out.put<uint32_t>(static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  out.put<uint32_t>(static_cast<uint32_t>(json.size()));
  out.put<uint32_t>(kChunkJson);
  out.put_span(std::span<const char>(json.data(), json.size()));
  out.put<uint32_t>(static_cast<uint32_t>(bin.size()));
  out.put<uint32_t>(kChunkBin);
  out.put_span(std::span<const std::byte>(bin));
  return std::move(out.bytes());
}

Status write_glb(const std::string& path, const motion::Motion& motion,
                 const motion::Skeleton& skeleton, const GltfExportOptions& options) {
  const std::vector<std::byte> bytes = glb_bytes(motion, skeleton, options);
  return write_file_atomic(path, bytes);
}

}  // namespace dancerl::interchange
