#pragma once
// `dancerl export`: a motion to FILE.bvh or FILE.glb (chosen by the extension), with the
// music (any format core/music reads) beside it as FILE.wav (neither format carries standard audio)
// and, on request, the rendered video beside it as FILE.mp4 (drawn by core/render, with the music
// muxed in). Everything is checked before the first file is written.

#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "storage/interchange/bvh_export.hpp"

namespace dancerl::interchange {

enum class ExportFormat { kBvh, kGlb };

// From the extension (.bvh / .glb, any case); an error names the path otherwise.
Result<ExportFormat> export_format(const std::string& path);

struct ExportOptions {
  std::string music_wav;        // <stem>.wav beside the output (a WAV copied, FLAC/OGG/MP3 decoded)
  bool with_video = false;      // also <stem>.mp4, rendered by core/render
  double body_height_m = 1.70;  // the skeleton the clip is exported on
  BvhUnits bvh_units = BvhUnits::kMetres;
};

struct ExportReport {
  std::string out;
  ExportFormat format = ExportFormat::kBvh;
  int frames = 0;
  double fps = 0;
  std::string music_copy;  // where the music went (empty: none)
  std::string video;       // the rendered video (empty: none)
  bool video_has_music = false;
  std::vector<std::string> warnings;
};

// The same path with another extension: "a/dance.glb" -> "a/dance.wav".
std::string beside(const std::string& path, const std::string& extension);

Result<ExportReport> export_motion(const motion::Motion& motion, const std::string& out,
                                   const ExportOptions& options = {});

}  // namespace dancerl::interchange
