// `dancerl music features FILE [--json | --csv]`: the 35-d EDGE music feature per frame
// (30 fps); `dancerl music beats FILE [--json]`: tempo and beat times. FILE is any audio
// libsndfile reads (WAV, FLAC, OGG, MP3); it is mixed to mono and resampled to 15360 Hz.

#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "core/music/audio.hpp"
#include "core/music/features.hpp"
#include "core/music/spectrum.hpp"

namespace dancerl::cli {
namespace {

// Floats are printed with 6 significant digits: the features are float32 and a table of
// 35 columns stays readable.
void print_features_table(const music::MusicFeatures& f, char separator) {
  const auto& names = music::feature_column_names();
  const bool csv = separator == ',';
  std::printf(csv ? "frame,time_s" : "%6s %8s", "frame", "time_s");
  for (const auto name : names) {
    if (csv) {
      std::printf(",%.*s", static_cast<int>(name.size()), name.data());
    } else {
      std::printf(" %10.*s", static_cast<int>(name.size()), name.data());
    }
  }
  std::printf("\n");
  for (int i = 0; i < f.frames; ++i) {
    const double t = static_cast<double>(i) / music::kFps;
    if (csv) {
      std::printf("%d,%.4f", i, t);
    } else {
      std::printf("%6d %8.3f", i, t);
    }
    for (int c = 0; c < music::kFeatureDim; ++c) {
      std::printf(csv ? ",%.6g" : " %10.4g", static_cast<double>(f.values(i, c)));
    }
    std::printf("\n");
  }
}

void print_features_json(const std::string& file, const music::MusicFeatures& f) {
  nlohmann::ordered_json j;
  j["file"] = file;
  j["sample_rate"] = music::kSampleRate;
  j["hop_length"] = music::kHopLength;
  j["fps"] = music::kFps;
  j["frames"] = f.frames;
  j["tempo_bpm"] = f.tempo_bpm;
  j["beat_times_s"] = f.beat_times_s;
  auto columns = nlohmann::ordered_json::array();
  for (const auto name : music::feature_column_names()) columns.push_back(std::string(name));
  j["columns"] = columns;
  auto data = nlohmann::ordered_json::array();
  for (int i = 0; i < f.frames; ++i) {
    auto row = nlohmann::ordered_json::array();
    for (int c = 0; c < music::kFeatureDim; ++c) row.push_back(f.values(i, c));
    data.push_back(std::move(row));
  }
  j["data"] = std::move(data);
  std::printf("%s\n", j.dump().c_str());
}

void print_beats(const std::string& file, const music::MusicFeatures& f, bool json) {
  std::vector<int> frames;
  for (int i = 0; i < f.frames; ++i) {
    if (f.values(i, music::kColumnBeat) > 0.5f) frames.push_back(i);
  }
  if (json) {
    nlohmann::ordered_json j;
    j["file"] = file;
    j["duration_s"] = static_cast<double>(f.frames) / music::kFps;
    j["tempo_bpm"] = f.tempo_bpm;
    j["beats"] = f.beat_times_s.size();
    j["beat_times_s"] = f.beat_times_s;
    j["beat_frames"] = frames;
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("%s: tempo %.2f BPM, %zu beats in %.2f s (frames at %d fps)\n", file.c_str(),
              f.tempo_bpm, f.beat_times_s.size(), static_cast<double>(f.frames) / music::kFps,
              music::kFps);
  std::printf("%6s %9s %6s\n", "beat", "time_s", "frame");
  for (size_t i = 0; i < f.beat_times_s.size(); ++i) {
    std::printf("%6zu %9.4f %6ld\n", i, f.beat_times_s[i],
                std::lround(f.beat_times_s[i] * music::kFps));
  }
}

}  // namespace

void add_music_commands(CLI::App& app) {
  auto* music_cmd = app.add_subcommand("music", "Music features (35-d at 30 fps) and beats");
  music_cmd->require_subcommand(1);

  {
    auto* features = music_cmd->add_subcommand(
        "features", "The 35-d EDGE music feature of every frame (30 fps) of an audio file");
    auto file = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    auto csv = std::make_shared<bool>(false);
    features->add_option("FILE", *file, "an audio file (WAV, FLAC, OGG, MP3)")
        ->required()
        ->check(readable_file());
    auto* json_flag = features->add_flag(
        "--json", *json,
        "one JSON object: sample_rate, fps, frames, tempo_bpm, beat_times_s, columns, data "
        "(frames x 35)");
    features->add_flag("--csv", *csv, "comma-separated, one header row")->excludes(json_flag);
    on_run(features, [file, json, csv] {
      const auto f = music::load_music_features(*file);
      if (!f) return report(f.error());
      if (*json) {
        print_features_json(*file, *f);
      } else {
        print_features_table(*f, *csv ? ',' : ' ');
      }
      return 0;
    });
  }

  {
    auto* beats = music_cmd->add_subcommand("beats", "Tempo and beat times of an audio file");
    auto file = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    beats->add_option("FILE", *file, "an audio file (WAV, FLAC, OGG, MP3)")
        ->required()
        ->check(readable_file());
    beats->add_flag("--json", *json, "one JSON object: tempo_bpm, beat_times_s, beat_frames");
    on_run(beats, [file, json] {
      const auto f = music::load_music_features(*file);
      if (!f) return report(f.error());
      print_beats(*file, *f, *json);
      return 0;
    });
  }
}

}  // namespace dancerl::cli
