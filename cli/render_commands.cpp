// `dancerl render MOTION --out FILE`: a .motion clip as a video (.mp4 / .avi, with the
// music muxed in when given) or, with --frame, one still (.png / .jpg). Body parts that
// penetrate a non-adjacent part (core/metrics/penetration.hpp) are painted red; with
// --imitated the humanoid's imitation (core/physics) is drawn beside the reference, with
// --beside OTHER a second clip (e.g. base model against fine-tuned, same music); --labels
// captions each side.

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "core/policy/policy_imitator.hpp"
#include "core/metrics/penetration.hpp"
#include "core/motion/motion_file.hpp"
#include "core/music/audio.hpp"
#include "core/physics/score.hpp"
#include "core/render/video.hpp"

namespace dancerl::cli {
namespace {

struct RenderArgs {
  std::string motion_path, out, music;
  std::string beside;               // a second clip drawn on the right
  std::vector<std::string> labels;  // captions of the clips, left (or only) first
  int width = 640, height = 480;
  double seconds = 0;  // 0: the whole clip
  int frame = -1;      // >= 0: a still of this frame
  double body_height_m = 1.70;
  bool imitated = false;       // reference and simulated humanoid side by side
  std::string imitator;        // --imitated with this policy file instead of the PD tracker
  bool highlight = true;       // penetrating parts in red
  double side_offset_m = 0.9;  // each body this far left / right of the middle
};

// Per-frame penetrating parts of `motion` at the renderer's rate.
Result<std::vector<std::uint32_t>> penetrating_parts(const motion::Motion& motion,
                                                     const motion::Skeleton& skeleton, double fps) {
  const motion::Motion at_rate =
      std::abs(motion.fps - fps) > 1e-9 ? motion::resample(motion, fps) : motion;
  auto result = metrics::penetration(at_rate, skeleton);
  if (!result) return std::unexpected(result.error());
  return std::move(result->parts_per_frame);
}

// The reference, and with --imitated the imitation beside it, each with its red parts.
Result<std::vector<render::BodyTrack>> make_tracks(const RenderArgs& args,
                                                   const motion::Motion& clip,
                                                   const render::RenderOptions& options) {
  const motion::Skeleton skeleton = motion::make_skeleton(args.body_height_m);
  std::vector<render::BodyTrack> tracks;
  std::vector<const motion::Motion*> motions{&clip};
  motion::Motion imitated;
  if (args.imitated) {
    physics::ScoreConfig config;
    config.height_m = args.body_height_m;
    config.features = false;
    physics::Scorer scorer(config);
    if (!args.imitator.empty()) {
      auto imitator = policy::PolicyImitator::load(args.imitator, skeleton);
      if (!imitator) return std::unexpected(imitator.error());
      scorer.set_imitator(std::move(*imitator));
    }
    auto score = scorer.score(clip);
    if (!score) return std::unexpected(Error{args.motion_path + ": " + score.error().message});
    std::printf("%s: r_imit %.4f, r_policy %.4f%s\n", args.motion_path.c_str(), score->r_imit,
                score->r_policy,
                score->failed
                    ? (", failed from frame " + std::to_string(score->first_failed_frame) + " (" +
                       score->failure + ")")
                          .c_str()
                    : "");
    imitated = std::move(score->imitated);
    motions.push_back(&imitated);
  } else if (!args.beside.empty()) {
    auto other = motion::read_motion(args.beside);
    if (!other) return std::unexpected(other.error());
    if (other->frames() == 0) return fail(args.beside + ": the clip has no frames");
    imitated = std::move(*other);
    motions.push_back(&imitated);
  }
  if (args.labels.size() > motions.size())
    return fail("--labels gives " + std::to_string(args.labels.size()) + " captions for " +
                std::to_string(motions.size()) + (motions.size() == 1 ? " clip" : " clips"));
  for (size_t i = 0; i < motions.size(); ++i) {
    render::BodyTrack track = render::make_track(*motions[i], skeleton, options.fps);
    if (i < args.labels.size()) track.label = args.labels[i];
    if (args.highlight) {
      auto parts = penetrating_parts(*motions[i], skeleton, options.fps);
      if (!parts) return std::unexpected(parts.error());
      track.highlighted_parts = std::move(*parts);
    }
    if (motions.size() == 2)  // the reference on the left of the picture, the other right
      track.style.offset = render::Vec3((i == 0 ? -1.0 : 1.0) * args.side_offset_m, 0, 0);
    tracks.push_back(std::move(track));
  }
  return tracks;
}

int run_render(const RenderArgs& args) {
  render::RenderOptions options;
  options.width = args.width;
  options.height = args.height;
  if (auto ok = render::check_size(args.width, args.height); !ok) return report(ok.error());
  if (auto ok = render::check_output_kind(args.out, args.frame >= 0); !ok) return report(ok.error());
  if (args.frame >= 0 && !args.music.empty())
    return report(Error{"--music makes no sense with --frame"});
  if (args.seconds < 0) return report(Error{"--seconds must be positive"});
  if (args.body_height_m < 0.5 || args.body_height_m > 2.5)
    return report(Error{"--body-height must be in 0.5..2.5 m"});

  const auto clip = motion::read_motion(args.motion_path);
  if (!clip) return report(clip.error());
  if (clip->frames() == 0) return report(Error{args.motion_path + ": the clip has no frames"});
  if (!args.music.empty())  // ffmpeg muxes it; the check gives the line every command gives
    if (auto ok = music::check_audio(args.music); !ok) return report(ok.error());
  const auto made = make_tracks(args, *clip, options);
  if (!made) return report(made.error());
  const std::span<const render::BodyTrack> tracks(*made);

  if (args.frame >= 0) {
    const auto image = render::render_still(tracks, args.frame, options);
    if (!image) return report(Error{args.motion_path + ": " + image.error().message});
    if (auto ok = render::write_still(args.out, *image); !ok) return report(ok.error());
    std::printf("%s: frame %d -> %s (%dx%d)\n", args.motion_path.c_str(), args.frame,
                args.out.c_str(), args.width, args.height);
    return 0;
  }

  render::VideoOptions video;
  if (args.seconds > 0) video.seconds = args.seconds;
  video.music_path = args.music;
  // The music decoded first: a damaged file is refused, not muxed as far as it goes.
  if (!args.music.empty())
    if (const auto music = music::decode_audio(args.music); !music) return report(music.error());
  const auto written = render::write_video(tracks, options, args.out, video);
  if (!written) return report(written.error());
  if (!written->warning.empty())
    std::fprintf(stderr, "dancerl: warning: %s\n", written->warning.c_str());
  std::printf(
      "%s: %d frames (%.2f s at %.0f fps, %dx%d%s) -> %s; drawing %.0f frames/s, "
      "%.2f s in all\n",
      args.motion_path.c_str(), written->frames, written->frames / options.fps, options.fps,
      args.width, args.height, written->music_muxed ? ", with music" : "", args.out.c_str(),
      written->frames / std::max(written->render_s, 1e-9), written->total_s);
  return written->mux_failed ? 1 : 0;
}

}  // namespace

void add_render_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "render",
      "Render a .motion clip: the body as shaded capsules on a checker floor, a camera "
      "following the dancer, 30 fps; a video (.mp4/.avi) or, with --frame, a still "
      "(.png/.jpg)");
  auto args = std::make_shared<RenderArgs>();
  cmd->add_option("MOTION", args->motion_path, "a .motion file")
      ->required()
      ->check(readable_file());
  cmd->add_option("--out", args->out, "the video (.mp4 mp4v, .avi MJPG) or still (.png, .jpg)")
      ->required();
  cmd->add_option("--music", args->music,
                  "music muxed into the video with ffmpeg (WAV, FLAC, OGG, MP3)")
      ->check(readable_file());
  cmd->add_option("--width", args->width, "image width in pixels (even, 16..4096)")
      ->capture_default_str();
  cmd->add_option("--height", args->height, "image height in pixels (even, 16..4096)")
      ->capture_default_str();
  cmd->add_option("--seconds", args->seconds, "render only the first seconds of the clip");
  cmd->add_option("--frame", args->frame, "write this one frame (0-based, at 30 fps) as a still");
  cmd->add_option("--body-height", args->body_height_m,
                  "height of the body the clip is played on (m)")
      ->capture_default_str();
  cmd->add_option("--labels", args->labels,
                  "captions at the top, LEFT[,RIGHT] (with --beside or --imitated), ASCII")
      ->delimiter(',')
      ->expected(1, 2);
  cmd->add_option("--imitator", args->imitator,
                  "with --imitated: a policy file (dancerl policy train) imitates instead of the PD tracker");
  cmd->add_flag("--imitated", args->imitated,
                "draw the simulated humanoid's imitation beside the reference (right)");
  cmd->add_option("--beside", args->beside,
                  "a second .motion drawn on the right (the shorter clip holds its last frame)")
      ->excludes("--imitated")
      ->check(readable_file());
  cmd->add_flag("!--no-highlight", args->highlight, "do not paint penetrating body parts red");
  on_run(cmd, [args] { return run_render(*args); });
}

}  // namespace dancerl::cli
