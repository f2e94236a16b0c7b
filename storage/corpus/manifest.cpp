#include "storage/corpus/manifest.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "core/common/binary_io.hpp"

namespace dancerl::corpus {
namespace {

using Json = nlohmann::ordered_json;

// Times and rates in the manifest are rounded to 1 us / 1e-6 so the text is short and
// the same on every run.
double rounded(double x) {
  return std::round(x * 1e6) / 1e6;
}

std::string join(const std::string& dir, const std::string& file) {
  return (std::filesystem::path(dir) / file).string();
}

// Reads typed fields and remembers the first problem as "file: path: what".
class FieldReader {
 public:
  explicit FieldReader(std::string file) : file_(std::move(file)) {}

  const Json* member(const Json& object, const std::string& path, const char* key) {
    if (!object.is_object()) return problem(path, "not an object");
    const auto it = object.find(key);
    if (it == object.end()) return problem(path + "." + key, "missing");
    return &*it;
  }
  double number(const Json& object, const std::string& path, const char* key) {
    const Json* v = member(object, path, key);
    if (v == nullptr) return 0;
    if (!v->is_number()) return problem(path + "." + key, "not a number"), 0;
    const double x = v->get<double>();
    if (!std::isfinite(x)) return problem(path + "." + key, "not finite"), 0;
    return x;
  }
  double positive(const Json& object, const std::string& path, const char* key) {
    const double x = number(object, path, key);
    if (v_ok() && !(x > 0)) problem(path + "." + key, "must be > 0");
    return x;
  }
  int integer(const Json& object, const std::string& path, const char* key, int min_value) {
    const Json* v = member(object, path, key);
    if (v == nullptr) return 0;
    if (!v->is_number_integer()) return problem(path + "." + key, "not an integer"), 0;
    const auto x = v->get<int64_t>();
    if (x < min_value || x > (int64_t{1} << 30))
      return problem(path + "." + key, "out of range: " + std::to_string(x)), 0;
    return static_cast<int>(x);
  }
  std::string text(const Json& object, const std::string& path, const char* key) {
    const Json* v = member(object, path, key);
    if (v == nullptr) return {};
    if (!v->is_string()) return problem(path + "." + key, "not a string"), std::string();
    return v->get<std::string>();
  }
  const Json* array(const Json& object, const std::string& path, const char* key) {
    const Json* v = member(object, path, key);
    if (v != nullptr && !v->is_array()) return problem(path + "." + key, "not an array");
    return v;
  }
  std::nullptr_t problem(const std::string& path, const std::string& what) {
    if (!error_) error_ = Error{file_ + ": " + path + ": " + what};
    return nullptr;
  }
  bool v_ok() const { return !error_.has_value(); }
  const std::optional<Error>& error() const { return error_; }

 private:
  std::string file_;
  std::optional<Error> error_;
};

Json artifact_json(const ArtifactLabel& a) {
  Json j;
  j["type"] = a.type;
  j["part"] = a.part;
  if (!a.target.empty()) j["target"] = a.target;
  j["start_frame"] = a.start_frame;
  j["end_frame"] = a.end_frame;
  j["magnitude"] = rounded(a.magnitude);
  return j;
}

}  // namespace

std::string_view split_name(Split split) {
  return split == Split::kTrain ? "train" : "test";
}

const TrackInfo* Corpus::find_track(std::string_view id) const {
  for (const TrackInfo& t : tracks)
    if (t.id == id) return &t;
  return nullptr;
}
std::string Corpus::track_path(const TrackInfo& track) const {
  return join(dir, track.file);
}
std::string Corpus::clip_path(const ClipInfo& clip) const {
  return join(dir, clip.file);
}

std::vector<std::string> Corpus::split_tracks(Split split) const {
  std::vector<std::string> ids;
  for (const TrackInfo& t : tracks)
    if (t.split == split) ids.push_back(t.id);
  return ids;
}

Status write_manifest(const Corpus& corpus, const std::string& dir) {
  Json j;
  j["format"] = "dancerl corpus manifest";
  j["generator_version"] = corpus.generator_version;
  j["seed"] = corpus.seed;
  j["artifact_share"] = rounded(corpus.artifact_share);
  j["window"] = {{"frames", corpus.window_frames}, {"stride_frames", corpus.window_stride_frames}};
  j["split"] = {{"train", corpus.split_tracks(Split::kTrain)},
                {"test", corpus.split_tracks(Split::kTest)}};
  Json tracks = Json::array();
  for (const TrackInfo& t : corpus.tracks) {
    Json beats = Json::array();
    for (const double b : t.beat_times_s) beats.push_back(rounded(b));
    tracks.push_back({{"id", t.id},
                      {"file", t.file},
                      {"style", t.style},
                      {"bpm", rounded(t.bpm)},
                      {"duration_s", rounded(t.duration_s)},
                      {"key", t.key},
                      {"sample_rate", t.sample_rate},
                      {"beats_per_bar", t.beats_per_bar},
                      {"first_beat_s", rounded(t.first_beat_s)},
                      {"beat_times_s", beats},
                      {"split", split_name(t.split)}});
  }
  j["tracks"] = tracks;
  Json clips = Json::array();
  for (const ClipInfo& c : corpus.clips) {
    Json artifacts = Json::array();
    for (const ArtifactLabel& a : c.artifacts) artifacts.push_back(artifact_json(a));
    Json moves = Json::array();
    for (const MoveSegment& m : c.moves)
      moves.push_back({{"name", m.name},
                       {"start_frame", m.start_frame},
                       {"end_frame", m.end_frame},
                       {"mirrored", m.mirrored}});
    clips.push_back({{"id", c.id},
                     {"track", c.track},
                     {"dancer", c.dancer},
                     {"file", c.file},
                     {"frames", c.frames},
                     {"fps", rounded(c.fps)},
                     {"artifacts", artifacts},
                     {"moves", moves}});
  }
  j["clips"] = clips;
  const std::string text = j.dump(1) + "\n";
  return write_file_atomic(join(dir, std::string(kManifestName)),
                           std::as_bytes(std::span<const char>(text.data(), text.size())));
}

Result<Corpus> load_corpus(const std::string& dir) {
  const std::string file = join(dir, std::string(kManifestName));
  auto bytes = read_file_bytes(file);
  if (!bytes) return std::unexpected(bytes.error());
  Json j;
  try {
    j = Json::parse(reinterpret_cast<const char*>(bytes->data()),
                    reinterpret_cast<const char*>(bytes->data() + bytes->size()));
  } catch (const nlohmann::json::parse_error& e) {
    return fail_file(file, std::string("not valid JSON: ") + e.what());
  }
  FieldReader r(file);
  Corpus corpus;
  corpus.dir = dir;
  corpus.generator_version = r.text(j, "manifest", "generator_version");
  if (const Json* seed = r.member(j, "manifest", "seed")) {
    if (!seed->is_number_unsigned())
      r.problem("manifest.seed", "not an unsigned integer");
    else
      corpus.seed = seed->get<uint64_t>();
  }
  corpus.artifact_share = r.number(j, "manifest", "artifact_share");
  if (const Json* w = r.member(j, "manifest", "window")) {
    corpus.window_frames = r.integer(*w, "window", "frames", 1);
    corpus.window_stride_frames = r.integer(*w, "window", "stride_frames", 1);
  }
  const Json* tracks = r.array(j, "manifest", "tracks");
  const Json* clips = r.array(j, "manifest", "clips");
  if (!r.v_ok()) return std::unexpected(*r.error());

  std::set<std::string> ids;
  for (size_t i = 0; i < tracks->size() && r.v_ok(); ++i) {
    const Json& t = (*tracks)[i];
    const std::string path = "tracks[" + std::to_string(i) + "]";
    TrackInfo info;
    info.id = r.text(t, path, "id");
    info.file = r.text(t, path, "file");
    info.style = r.text(t, path, "style");
    info.bpm = r.positive(t, path, "bpm");
    info.duration_s = r.positive(t, path, "duration_s");
    info.key = r.text(t, path, "key");
    info.sample_rate = r.integer(t, path, "sample_rate", 1000);
    info.beats_per_bar = r.integer(t, path, "beats_per_bar", 1);
    info.first_beat_s = r.number(t, path, "first_beat_s");
    if (const Json* beats = r.array(t, path, "beat_times_s")) {
      for (size_t k = 0; k < beats->size(); ++k) {
        const Json& b = (*beats)[k];
        const std::string at = path + ".beat_times_s[" + std::to_string(k) + "]";
        if (!b.is_number()) {
          r.problem(at, "not a number");
          break;
        }
        const double x = b.get<double>();
        if (!info.beat_times_s.empty() && !(x > info.beat_times_s.back())) {
          r.problem(at, "beat times must increase");
          break;
        }
        info.beat_times_s.push_back(x);
      }
    }
    const std::string split = r.text(t, path, "split");
    if (r.v_ok() && split != "train" && split != "test")
      r.problem(path + ".split", "must be \"train\" or \"test\", not \"" + split + "\"");
    info.split = split == "test" ? Split::kTest : Split::kTrain;
    if (r.v_ok() && !ids.insert(info.id).second) r.problem(path + ".id", "duplicate id " + info.id);
    if (r.v_ok() && !std::filesystem::exists(join(dir, info.file)))
      r.problem(path + ".file", join(dir, info.file) + " does not exist");
    corpus.tracks.push_back(std::move(info));
  }
  std::set<std::string> clip_ids;
  for (size_t i = 0; i < clips->size() && r.v_ok(); ++i) {
    const Json& c = (*clips)[i];
    const std::string path = "clips[" + std::to_string(i) + "]";
    ClipInfo info;
    info.id = r.text(c, path, "id");
    info.track = r.text(c, path, "track");
    info.dancer = r.text(c, path, "dancer");
    info.file = r.text(c, path, "file");
    info.frames = r.integer(c, path, "frames", 1);
    info.fps = r.positive(c, path, "fps");
    if (r.v_ok() && corpus.find_track(info.track) == nullptr)
      r.problem(path + ".track", "unknown track " + info.track);
    if (r.v_ok() && !clip_ids.insert(info.id).second)
      r.problem(path + ".id", "duplicate id " + info.id);
    if (r.v_ok() && !std::filesystem::exists(join(dir, info.file)))
      r.problem(path + ".file", join(dir, info.file) + " does not exist");
    if (const Json* artifacts = r.array(c, path, "artifacts")) {
      for (size_t k = 0; k < artifacts->size() && r.v_ok(); ++k) {
        const Json& a = (*artifacts)[k];
        const std::string at = path + ".artifacts[" + std::to_string(k) + "]";
        ArtifactLabel label;
        label.type = r.text(a, at, "type");
        label.part = r.text(a, at, "part");
        if (a.is_object() && a.contains("target")) label.target = r.text(a, at, "target");
        label.start_frame = r.integer(a, at, "start_frame", 0);
        label.end_frame = r.integer(a, at, "end_frame", 0);
        label.magnitude = r.number(a, at, "magnitude");
        if (r.v_ok() && label.type != kArmThroughBody && label.type != kFootSkate &&
            label.type != kFloating)
          r.problem(at + ".type", "unknown artifact type \"" + label.type + "\"");
        if (r.v_ok() && !(label.start_frame < label.end_frame && label.end_frame <= info.frames))
          r.problem(at, "frames [" + std::to_string(label.start_frame) + ", " +
                            std::to_string(label.end_frame) + ") not inside the clip");
        info.artifacts.push_back(std::move(label));
      }
    }
    if (c.is_object() && c.contains("moves")) {
      if (const Json* moves = r.array(c, path, "moves")) {
        for (size_t k = 0; k < moves->size() && r.v_ok(); ++k) {
          const Json& m = (*moves)[k];
          const std::string at = path + ".moves[" + std::to_string(k) + "]";
          MoveSegment seg;
          seg.name = r.text(m, at, "name");
          seg.start_frame = r.integer(m, at, "start_frame", 0);
          seg.end_frame = r.integer(m, at, "end_frame", 0);
          const Json* mirrored = r.member(m, at, "mirrored");
          if (mirrored != nullptr && !mirrored->is_boolean())
            r.problem(at + ".mirrored", "not a boolean");
          seg.mirrored = mirrored != nullptr && mirrored->is_boolean() && mirrored->get<bool>();
          info.moves.push_back(std::move(seg));
        }
      }
    }
    corpus.clips.push_back(std::move(info));
  }
  if (!r.v_ok()) return std::unexpected(*r.error());
  return corpus;
}

std::vector<Window> windows(const Corpus& corpus, Split split, const WindowOptions& options) {
  std::vector<Window> out;
  for (size_t i = 0; i < corpus.clips.size(); ++i) {
    const ClipInfo& clip = corpus.clips[i];
    const TrackInfo* track = corpus.find_track(clip.track);
    if (track == nullptr || track->split != split) continue;
    if (!options.include_artifact_clips && !clip.artifacts.empty()) continue;
    for (int start = 0; start + options.window_frames <= clip.frames;
         start += options.stride_frames)
      out.push_back({static_cast<int>(i), start});
  }
  return out;
}

CorpusSummary summarize(const Corpus& corpus) {
  CorpusSummary s;
  s.tracks = static_cast<int>(corpus.tracks.size());
  s.clips = static_cast<int>(corpus.clips.size());
  std::map<std::string, int> styles, track_splits, clip_splits, artifacts;
  for (const TrackInfo& t : corpus.tracks) {
    ++styles[t.style];
    ++track_splits[std::string(split_name(t.split))];
    s.music_s += t.duration_s;
  }
  for (const ClipInfo& c : corpus.clips) {
    s.frames += c.frames;
    const TrackInfo* t = corpus.find_track(c.track);
    ++clip_splits[std::string(split_name(t != nullptr ? t->split : Split::kTrain))];
    if (!c.artifacts.empty()) ++s.clips_with_artifacts;
    for (const ArtifactLabel& a : c.artifacts) ++artifacts[a.type];
  }
  const auto to_vector = [](const std::map<std::string, int>& m) {
    return std::vector<std::pair<std::string, int>>(m.begin(), m.end());
  };
  s.tracks_per_style = to_vector(styles);
  s.tracks_per_split = to_vector(track_splits);
  s.clips_per_split = to_vector(clip_splits);
  s.artifacts_per_type = to_vector(artifacts);
  WindowOptions options;
  options.window_frames = corpus.window_frames;
  options.stride_frames = corpus.window_stride_frames;
  s.train_windows = static_cast<int>(windows(corpus, Split::kTrain, options).size());
  s.test_windows = static_cast<int>(windows(corpus, Split::kTest, options).size());
  return s;
}

}  // namespace dancerl::corpus
