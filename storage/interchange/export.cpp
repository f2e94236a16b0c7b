#include "storage/interchange/export.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/common/binary_io.hpp"
#include "core/music/audio.hpp"
#include "core/render/video.hpp"
#include "storage/interchange/gltf_export.hpp"

namespace dancerl::interchange {
namespace {

namespace fs = std::filesystem;

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return fs::exists(b, ec) && fs::equivalent(a, b, ec);
}

}  // namespace

Result<ExportFormat> export_format(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".bvh") return ExportFormat::kBvh;
  if (ext == ".glb") return ExportFormat::kGlb;
  return fail_file(path, "unknown export format '" + ext + "' (use .bvh or .glb)");
}

std::string beside(const std::string& path, const std::string& extension) {
  return fs::path(path).replace_extension(extension).string();
}

bool is_riff_wav(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char header[12] = {};
  in.read(header, sizeof header);
  return in.gcount() == 12 && std::string_view(header, 4) == "RIFF" &&
         std::string_view(header + 8, 4) == "WAVE";
}

Result<ExportReport> export_motion(const motion::Motion& motion, const std::string& out,
                                   const ExportOptions& options) {
  const auto format = export_format(out);
  if (!format) return std::unexpected(format.error());
  if (motion.frames() == 0) return fail_file(out, "the motion has no frames");
  if (!(motion.fps > 0) || !std::isfinite(motion.fps))
    return fail_file(out, "the motion's fps is not positive");
  if (!(options.body_height_m >= 0.5 && options.body_height_m <= 2.5))
    return fail("--body-height must be in 0.5..2.5 m");
  ExportReport report;
  report.out = out;
  report.format = *format;
  report.frames = motion.frames();
  report.fps = motion.fps;
  const std::string music_copy = options.music_wav.empty() ? "" : beside(out, ".wav");
  if (!options.music_wav.empty()) {
    if (auto ok = music::check_audio(options.music_wav); !ok) return std::unexpected(ok.error());
  }
  const motion::Skeleton skeleton = motion::make_skeleton(options.body_height_m);

  if (*format == ExportFormat::kBvh) {
    BvhExportOptions bvh;
    bvh.units = options.bvh_units;
    if (auto ok = write_bvh(out, motion, skeleton, bvh); !ok) return std::unexpected(ok.error());
  } else {
    GltfExportOptions gltf;
    if (!music_copy.empty()) gltf.music_file = fs::path(music_copy).filename().string();
    if (auto ok = write_glb(out, motion, skeleton, gltf); !ok) return std::unexpected(ok.error());
  }

  if (!music_copy.empty()) {
    if (same_file(options.music_wav, music_copy)) {
      report.music_copy = music_copy;             // already there
    } else if (is_riff_wav(options.music_wav)) {  // a WAV is copied byte for byte
      auto bytes = read_file_bytes(options.music_wav);
      if (!bytes) return std::unexpected(bytes.error());
      if (auto ok = write_file_atomic(music_copy, *bytes); !ok) return std::unexpected(ok.error());
      report.music_copy = music_copy;
    } else {  // FLAC, OGG, MP3: decoded to 16-bit PCM, since DCCs' importers read WAV
      if (auto ok = music::write_as_wav(options.music_wav, music_copy); !ok)
        return std::unexpected(ok.error());
      report.music_copy = music_copy;
    }
  }

  if (options.with_video) {
    // core/render's library, the same code as `dancerl render`: 640x480 at 30 fps.
    const std::string video_path = beside(out, ".mp4");
    render::RenderOptions render_options;
    const render::BodyTrack track = render::make_track(motion, skeleton, render_options.fps);
    render::VideoOptions video;
    video.music_path = options.music_wav;
    const auto written = render::write_video(std::span<const render::BodyTrack>(&track, 1),
                                             render_options, video_path, video);
    if (!written) return std::unexpected(written.error());
    if (!written->warning.empty()) report.warnings.push_back(written->warning);
    if (written->mux_failed)
      return fail_file(video_path, "muxing the music failed: " + written->warning);
    report.video = video_path;
    report.video_has_music = written->music_muxed;
  }
  return report;
}

}  // namespace dancerl::interchange
