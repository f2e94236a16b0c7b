#pragma once
// Clips to pictures: bodies moving over frames (tracks), the camera that follows them,
// a still frame as an image, and a whole clip as a video (mp4v .mp4 or MJPG .avi) with the
// music muxed in by ffmpeg when given.

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/fk.hpp"
#include "core/render/renderer.hpp"

namespace dancerl::render {

// One body over time, at the renderer's frame rate.
struct BodyTrack {
  motion::RowMatrixXd positions;      // (frames x 72) world joint positions, m
  std::vector<Vec3> face_directions;  // (frames) where the face looks; may be empty
  BodyStyle style;
  // Per frame, bit j set: part j is drawn in highlight_colour (e.g. it penetrates the body
  // or the floor). Empty: nothing highlighted.
  std::vector<std::uint32_t> highlighted_parts;
  cv::Scalar highlight_colour{40, 40, 230};  // red
  // A caption at the top of the picture, above the track's side (left, middle or right by
  // the sign of style.offset.x), e.g. which model danced it. Empty: none.
  std::string label;

  int frames() const { return static_cast<int>(positions.rows()); }
};

// A track from a motion: resampled to `fps` when needed, then forward kinematics.
BodyTrack make_track(const motion::Motion& motion, const motion::Skeleton& skeleton, double fps);
// A track from joint positions already computed.
BodyTrack make_track(const motion::Kinematics& kinematics);

// Writes each track's label onto `image` (white with a dark outline, ASCII only).
void draw_labels(cv::Mat& image, std::span<const BodyTrack> tracks);

// The bodies of frame `frame` (a shorter track holds its last frame).
std::vector<BodyInstance> bodies_at(std::span<const BodyTrack> tracks, int frame);

// Follows the mean pelvis of the tracks frame by frame, as a video does.
class TrackCamera {
 public:
  explicit TrackCamera(const RenderOptions& options)
      : follower_(options.camera, options.width, options.height), dt_s_(1.0 / options.fps) {}
  Camera update(std::span<const BodyInstance> bodies);

 private:
  CameraFollower follower_;
  double dt_s_;
};

struct VideoOptions {
  std::optional<double> seconds;  // render only the first seconds (default: all)
  std::string music_path;         // WAV muxed in with ffmpeg when not empty
};

struct VideoReport {
  int frames = 0;
  double render_s = 0;  // wall time spent drawing
  double total_s = 0;   // including encoding and muxing
  bool music_muxed = false;
  std::string warning;      // ffmpeg missing or failing: the video at the path is silent
  bool mux_failed = false;  // ffmpeg ran and failed (missing ffmpeg is only a warning)
};

// Frames in [0, max track length) capped by options.seconds; 0 when there is nothing.
int video_frame_count(std::span<const BodyTrack> tracks, const RenderOptions& render,
                      const VideoOptions& video);

// The still frame `frame` with the camera a video would have there.
Result<cv::Mat> render_still(std::span<const BodyTrack> tracks, int frame,
                             const RenderOptions& options);

// Writes a still as .png or .jpg (to a temporary file first, then renamed).
Status write_still(const std::string& path, const cv::Mat& image);

// Writes the video: .mp4 (mp4v) or .avi (MJPG), chosen by the extension. The video goes to
// a temporary file in the same folder first and is renamed (or muxed with the music by
// ffmpeg) into `path`, so `path` is never half-written.
Result<VideoReport> write_video(std::span<const BodyTrack> tracks, const RenderOptions& options,
                                const std::string& path, const VideoOptions& video);

// Checks the size before anything is allocated: 16..4096, even (the video codecs need it).
Status check_size(int width, int height);

// Checks that `path` names a file write_still (still) or write_video can write, by its
// extension, so that a command can refuse it before the work that would make the picture.
Status check_output_kind(const std::string& path, bool still);

}  // namespace dancerl::render
