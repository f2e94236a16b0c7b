// `dancerl motion info` and `dancerl motion import`: inspect a .motion file, and turn an
// AMASS-style npz into one (core/motion/README.md has the conventions).

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "core/motion/motion_file.hpp"
#include "core/motion/npz_import.hpp"

namespace dancerl::cli {
namespace {

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

struct Summary {
  int frames = 0;
  double fps = 0, duration_s = 0;
  double travel_m = 0;        // horizontal path length of the root
  double displacement_m = 0;  // horizontal distance first → last frame
  double root_z_min = 0, root_z_max = 0;
};

Summary summarize(const motion::Motion& m) {
  Summary s;
  s.frames = m.frames();
  s.fps = m.fps;
  s.duration_s = m.duration_s();
  if (s.frames == 0) return s;
  for (int f = 1; f < s.frames; ++f)
    s.travel_m +=
        (m.root_position.block<1, 2>(f, 0) - m.root_position.block<1, 2>(f - 1, 0)).norm();
  s.displacement_m =
      (m.root_position.block<1, 2>(s.frames - 1, 0) - m.root_position.block<1, 2>(0, 0)).norm();
  s.root_z_min = m.root_position.col(2).minCoeff();
  s.root_z_max = m.root_position.col(2).maxCoeff();
  return s;
}

void print_summary(const std::string& path, const Summary& s, bool json) {
  if (json) {
    std::printf(
        "{\"file\": %s, \"frames\": %d, \"fps\": %.6g, \"duration_s\": %.6g, "
        "\"joints\": %d, \"root_travel_m\": %.6g, \"root_displacement_m\": %.6g, "
        "\"root_z_min_m\": %.6g, \"root_z_max_m\": %.6g, \"checksum_ok\": true}\n",
        json_string(path).c_str(), s.frames, s.fps, s.duration_s, motion::kNumJoints, s.travel_m,
        s.displacement_m, s.root_z_min, s.root_z_max);
    return;
  }
  std::printf("%s\n", path.c_str());
  std::printf("  frames        %d (%d joints)\n", s.frames, motion::kNumJoints);
  std::printf("  fps           %.6g\n", s.fps);
  std::printf("  duration      %.3f s\n", s.duration_s);
  std::printf("  root travel   %.3f m over the floor (%.3f m first to last frame)\n", s.travel_m,
              s.displacement_m);
  std::printf("  root height   %.3f .. %.3f m\n", s.root_z_min, s.root_z_max);
  std::printf("  checksum      ok\n");
}

}  // namespace

void add_motion_commands(CLI::App& app) {
  auto* motion_cmd = app.add_subcommand("motion", "Inspect and import motion clips");
  motion_cmd->require_subcommand(1);

  {
    auto* info = motion_cmd->add_subcommand(
        "info", "Frames, fps, duration and root travel of a .motion file (checks its checksum)");
    auto file = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    info->add_option("FILE", *file, "a .motion file")->required()->check(readable_file());
    info->add_flag("--json", *json, "print one JSON object");
    on_run(info, [file, json] {
      const auto m = motion::read_motion(*file);
      if (!m) return report(m.error());
      print_summary(*file, summarize(*m), *json);
      return 0;
    });
  }

  {
    auto* import = motion_cmd->add_subcommand(
        "import", "Convert an AMASS-style npz (poses, trans, mocap_framerate) to a .motion file");
    struct Args {
      std::string npz, out, up = "z";
      double fps = 30.0, height_m = 1.70;
      bool no_ground = false;
    };
    auto args = std::make_shared<Args>();
    import
        ->add_option("NPZ", args->npz, "an npz with poses (N x 72/156/165), trans, mocap_framerate")
        ->required()
        ->check(readable_file());
    import->add_option("--out", args->out, "the .motion file to write")->required();
    import->add_option("--up", args->up, "the file's up axis: z (AMASS) or y (SMPL, AIST++)")
        ->check(CLI::IsMember({"y", "z"}))
        ->capture_default_str();
    import->add_option("--fps", args->fps, "frame rate to resample to")
        ->check(cli::greater_than(0))
        ->capture_default_str();
    import
        ->add_option("--height", args->height_m,
                     "body height used to put the feet on the floor (m)")
        ->check(cli::range(0.5, 2.5))
        ->capture_default_str();
    import->add_flag("--no-ground", args->no_ground, "keep the file's vertical translation");
    on_run(import, [args] {
      motion::NpzImportOptions options;
      options.up = args->up == "y" ? motion::UpAxis::kY : motion::UpAxis::kZ;
      options.target_fps = args->fps;
      options.ground = !args->no_ground;
      const auto m =
          motion::import_npz(args->npz, motion::make_skeleton(args->height_m), options);
      if (!m) return report(m.error());
      if (auto s = motion::write_motion(args->out, *m); !s) return report(s.error());
      const Summary sum = summarize(*m);
      std::printf("%s: %d frames at %.6g fps (%.2f s), root travel %.2f m -> %s\n",
                  args->npz.c_str(), sum.frames, sum.fps, sum.duration_s, sum.travel_m,
                  args->out.c_str());
      return 0;
    });
  }
}

}  // namespace dancerl::cli
