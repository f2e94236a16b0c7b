// `dancerl export MOTION --out FILE.bvh|FILE.glb`, `dancerl import FILE.bvh --out MOTION`,
// and `dancerl corpus add DIR CLIP --music WAV` (registered on the corpus command group
// when it exists). The work is in storage/interchange/.

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "cli/command.hpp"
#include "core/motion/motion_file.hpp"
#include "storage/interchange/bvh_import.hpp"
#include "storage/interchange/corpus_add.hpp"
#include "storage/interchange/export.hpp"

namespace dancerl::cli {
namespace {

using interchange::BvhUnits;
using interchange::ExportFormat;

struct ExportArgs {
  std::string motion_path, out, music, units = "m";
  bool with_video = false;
  double body_height_m = 1.70;
};

int run_export(const ExportArgs& args) {
  interchange::ExportOptions options;
  options.music_wav = args.music;
  options.with_video = args.with_video;
  options.body_height_m = args.body_height_m;
  if (args.units != "m" && args.units != "cm") return report(Error{"--units must be m or cm"});
  options.bvh_units = args.units == "cm" ? BvhUnits::kCentimetres : BvhUnits::kMetres;
  if (auto format = interchange::export_format(args.out); !format) return report(format.error());
  const auto clip = motion::read_motion(args.motion_path);
  if (!clip) return report(clip.error());
  const auto done = interchange::export_motion(*clip, args.out, options);
  if (!done) return report(done.error());
  for (const std::string& w : done->warnings)
    std::fprintf(stderr, "dancerl: warning: %s\n", w.c_str());
  const bool bvh = done->format == ExportFormat::kBvh;
  std::printf("%s: %d frames at %g fps (%.3f s) -> %s (%s)\n", args.motion_path.c_str(),
              done->frames, done->fps, done->frames / done->fps, done->out.c_str(),
              bvh ? (args.units == "cm" ? "BVH, y up, centimetres, rotations ZXY in degrees"
                                        : "BVH, y up, metres, rotations ZXY in degrees")
                  : "glTF 2.0 binary, y up, metres, 24-joint skin with a box mesh, 1 animation");
  if (!done->music_copy.empty())
    std::printf("music: copied to %s (%s has no standard audio track; keep the two together)\n",
                done->music_copy.c_str(), bvh ? "BVH" : "glTF");
  if (!done->video.empty())
    std::printf("video: %s (rendered with the dancerl_render library%s)\n", done->video.c_str(),
                done->video_has_music ? ", music muxed in" : "");
  return 0;
}

struct ImportArgs {
  std::string bvh_path, out;
  double scale = 0;  // 0: detect
};

void print_import(const std::string& path, const interchange::BvhImport& imported) {
  for (const std::string& w : imported.warnings)
    std::fprintf(stderr, "dancerl: warning: %s: %s\n", path.c_str(), w.c_str());
  std::printf(
      "%s: %d joints (%s names), %d frames at %g fps, unit %s (%g m per unit, hip height %.3f m)"
      " -> %d frames at %g fps (%.3f s)\n",
      path.c_str(), imported.source_joints, imported.naming.c_str(), imported.source_frames,
      imported.source_fps, imported.unit.c_str(), imported.scale_m_per_unit,
      imported.source_hip_height * imported.scale_m_per_unit, imported.motion.frames(),
      imported.motion.fps, imported.motion.duration_s());
}

bool is_bvh(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".bvh";
}

int run_import(const ImportArgs& args) {
  if (!is_bvh(args.bvh_path))
    return report(Error{args.bvh_path + ": import reads BVH files (.bvh) only"});
  interchange::BvhImportOptions options;
  if (args.scale != 0) options.scale_m_per_unit = args.scale;
  const auto imported = interchange::import_bvh(args.bvh_path, options);
  if (!imported) return report(imported.error());
  if (auto ok = motion::write_motion(args.out, imported->motion); !ok) return report(ok.error());
  print_import(args.bvh_path, *imported);
  std::printf("wrote %s\n", args.out.c_str());
  return 0;
}

struct CorpusAddArgs {
  std::string dir, clip_path, music, id, dancer = "imported", style = "imported", split = "train";
  double scale = 0;
};

int run_corpus_add(const CorpusAddArgs& args) {
  if (args.split != "train" && args.split != "test")
    return report(Error{"--split must be train or test"});
  std::optional<motion::Motion> clip;
  if (is_bvh(args.clip_path)) {
    interchange::BvhImportOptions options;
    if (args.scale != 0) options.scale_m_per_unit = args.scale;
    auto imported = interchange::import_bvh(args.clip_path, options);
    if (!imported) return report(imported.error());
    print_import(args.clip_path, *imported);
    clip = std::move(imported->motion);
  } else {
    auto read = motion::read_motion(args.clip_path);
    if (!read) return report(read.error());
    clip = std::move(*read);
  }
  interchange::AddClipOptions options;
  options.clip_id =
      args.id.empty() ? std::filesystem::path(args.clip_path).stem().string() : args.id;
  options.music_wav = args.music;
  options.dancer = args.dancer;
  options.style = args.style;
  options.split = args.split == "test" ? corpus::Split::kTest : corpus::Split::kTrain;
  const auto added = interchange::add_clip_to_corpus(args.dir, *clip, options);
  if (!added) return report(added.error());
  for (const std::string& w : added->warnings)
    std::fprintf(stderr, "dancerl: warning: %s\n", w.c_str());
  std::printf(
      "%s: %s clip '%s' (%d frames, %s) with music %s (%.1f s, %.1f bpm, %d beats), "
      "%d %s windows\n",
      args.dir.c_str(), added->new_corpus ? "new corpus," : "added", added->clip_id.c_str(),
      added->frames, added->clip_file.c_str(), added->track_file.c_str(), added->music_s,
      added->tempo_bpm, added->beats, added->windows, args.split.c_str());
  return 0;
}

void add_corpus_add(CLI::App& app) {
  // The corpus group belongs to cli/corpus_commands.cpp; add "add" only when the group
  // exists and has no "add" of its own.
  const auto groups = app.get_subcommands([](CLI::App* s) { return s->get_name() == "corpus"; });
  if (groups.empty()) return;
  CLI::App* group = groups.front();
  if (!group->get_subcommands([](CLI::App* s) { return s->get_name() == "add"; }).empty()) return;
  auto args = std::make_shared<CorpusAddArgs>();
  CLI::App* cmd = group->add_subcommand(
      "add",
      "Add a clip (.motion, or .bvh imported as by `dancerl import`) and its music to a "
      "corpus folder (created when it has no manifest.json)");
  cmd->add_option("DIR", args->dir, "Corpus folder")->required();
  cmd->add_option("CLIP", args->clip_path, "A .motion or .bvh file")
      ->required()
      ->check(readable_file());
  cmd->add_option("--music", args->music, "The clip's music (WAV or anything libsndfile reads)")
      ->required()
      ->check(readable_file());
  cmd->add_option("--id", args->id, "Clip and track id (default: the clip file's stem)");
  cmd->add_option("--dancer", args->dancer, "Dancer name")->capture_default_str();
  cmd->add_option("--style", args->style, "Music style")->capture_default_str();
  cmd->add_option("--split", args->split, "train or test")->capture_default_str();
  cmd->add_option("--scale", args->scale, "BVH only: metres per file unit (default: detected)");
  on_run(cmd, [args] { return run_corpus_add(*args); });
}

}  // namespace

void add_interchange_commands(CLI::App& app) {
  auto ex = std::make_shared<ExportArgs>();
  CLI::App* export_cmd = app.add_subcommand(
      "export",
      "Export a .motion clip to BVH (.bvh) or glTF 2.0 binary (.glb), y up, metres, "
      "with its music and video beside it");
  export_cmd->add_option("MOTION", ex->motion_path, "a .motion file")
      ->required()
      ->check(readable_file());
  export_cmd->add_option("--out", ex->out, "FILE.bvh or FILE.glb")->required();
  export_cmd->add_option("--music", ex->music,
                         "music (WAV, FLAC, OGG, MP3) beside the output as FILE.wav")
      ->check(readable_file());
  export_cmd->add_flag("--with-video", ex->with_video,
                       "also render FILE.mp4 beside it (with the music)");
  export_cmd->add_option("--body-height", ex->body_height_m, "height of the exported skeleton (m)")
      ->capture_default_str();
  export_cmd->add_option("--units", ex->units, "BVH length unit: m or cm")->capture_default_str();
  on_run(export_cmd, [ex] { return run_export(*ex); });

  auto im = std::make_shared<ImportArgs>();
  CLI::App* import_cmd = app.add_subcommand(
      "import",
      "Import a BVH (SMPL-24 names, or CMU / Mixamo mocap names) into a .motion at 30 fps");
  import_cmd->add_option("FILE", im->bvh_path, "a .bvh file")->required()->check(readable_file());
  import_cmd->add_option("--out", im->out, "the .motion to write")->required();
  import_cmd->add_option("--scale", im->scale,
                         "metres per file unit (default: detected from the hip height)");
  on_run(import_cmd, [im] { return run_import(*im); });

  add_corpus_add(app);
}

}  // namespace dancerl::cli
