#include "storage/interchange/corpus_add.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/motion/motion_file.hpp"
#include "core/music/audio.hpp"
#include "core/music/features.hpp"

namespace dancerl::interchange {
namespace {

namespace fs = std::filesystem;

bool valid_id(const std::string& id) {
  return !id.empty() && id.size() <= 128 && std::all_of(id.begin(), id.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-';
  });
}

}  // namespace

Result<AddedClip> add_clip_to_corpus(const std::string& corpus_dir, const motion::Motion& clip,
                                     const AddClipOptions& options) {
  if (!valid_id(options.clip_id))
    return fail("clip id '" + options.clip_id + "' must be 1..128 characters of A-Z a-z 0-9 _ -");
  if (options.music_wav.empty())
    return fail(corpus_dir +
                ": a corpus clip needs its music (every clip of the manifest names a "
                "track); pass --music WAV");
  if (clip.frames() == 0) return fail("clip '" + options.clip_id + "' has no frames");
  const std::string manifest = (fs::path(corpus_dir) / corpus::kManifestName).string();

  AddedClip added;
  added.clip_id = options.clip_id;
  corpus::Corpus corpus;
  if (fs::exists(manifest)) {
    auto loaded = corpus::load_corpus(corpus_dir);
    if (!loaded) return std::unexpected(loaded.error());
    corpus = std::move(*loaded);
  } else {
    corpus.generator_version = "dancerl-import 1";
    added.new_corpus = true;
  }
  corpus.dir = corpus_dir;
  for (const corpus::ClipInfo& c : corpus.clips)
    if (c.id == options.clip_id)
      return fail_file(manifest, "a clip '" + options.clip_id + "' already exists");
  if (corpus.find_track(options.clip_id) != nullptr)
    return fail_file(manifest, "a track '" + options.clip_id + "' already exists");

  // The music: decoded (errors name the file), tempo and beats, stored as mono 16-bit PCM.
  const auto audio = music::decode_audio(options.music_wav);
  if (!audio) return std::unexpected(audio.error());
  const auto features = music::load_music_features(options.music_wav);
  if (!features) return std::unexpected(features.error());
  if (!(features->tempo_bpm > 0) || features->beat_times_s.empty())
    return fail_file(options.music_wav, "no tempo or beats found (the manifest needs a bpm)");

  const motion::Motion at_30 =
      std::abs(clip.fps - 30.0) < 1e-9 ? clip : motion::resample(clip, 30.0);
  added.clip_file = "motions/" + options.clip_id + ".motion";
  added.track_file = "music/" + options.clip_id + ".wav";
  std::error_code ec;
  fs::create_directories(fs::path(corpus_dir) / "motions", ec);
  fs::create_directories(fs::path(corpus_dir) / "music", ec);
  if (ec) return fail_file(corpus_dir, "cannot create the corpus folders (" + ec.message() + ")");
  if (auto ok = music::write_wav((fs::path(corpus_dir) / added.track_file).string(), audio->samples,
                                 audio->sample_rate);
      !ok)
    return std::unexpected(ok.error());
  if (auto ok = motion::write_motion((fs::path(corpus_dir) / added.clip_file).string(), at_30); !ok)
    return std::unexpected(ok.error());

  corpus::TrackInfo track;
  track.id = options.clip_id;
  track.file = added.track_file;
  track.style = options.style;
  track.bpm = features->tempo_bpm;
  track.duration_s = audio->duration_s();
  track.key = "unknown";
  track.sample_rate = audio->sample_rate;
  track.first_beat_s = features->beat_times_s.front();
  track.beat_times_s = features->beat_times_s;
  track.split = options.split;
  corpus.tracks.push_back(track);

  corpus::ClipInfo info;
  info.id = options.clip_id;
  info.track = track.id;
  info.dancer = options.dancer;
  info.file = added.clip_file;
  info.frames = at_30.frames();
  info.fps = 30.0;
  corpus.clips.push_back(info);
  if (auto ok = corpus::write_manifest(corpus, corpus_dir); !ok) return std::unexpected(ok.error());

  added.frames = info.frames;
  added.music_s = track.duration_s;
  added.tempo_bpm = track.bpm;
  added.beats = static_cast<int>(track.beat_times_s.size());
  corpus::WindowOptions window;
  window.window_frames = corpus.window_frames;
  window.stride_frames = corpus.window_stride_frames;
  for (const corpus::Window& w : corpus::windows(corpus, options.split, window))
    if (w.clip == static_cast<int>(corpus.clips.size()) - 1) ++added.windows;
  if (added.windows == 0)
    added.warnings.push_back("the clip (" + std::to_string(info.frames) +
                             " frames) is shorter than one training window (" +
                             std::to_string(corpus.window_frames) + " frames)");
  if (std::abs(track.duration_s - at_30.duration_s()) > 1.0)
    added.warnings.push_back("the music lasts " + std::to_string(track.duration_s) +
                             " s, the clip " + std::to_string(at_30.duration_s()) + " s");
  return added;
}

}  // namespace dancerl::interchange
