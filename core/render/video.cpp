#include "core/render/video.hpp"

#include <spawn.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

extern char** environ;

namespace dancerl::render {
namespace {

namespace fs = std::filesystem;

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// "dir/name.tmp.<pid>.ext": same folder (so rename is atomic), same extension (so the
// writer picks the same container).
std::string temporary_path(const std::string& path, const std::string& tag) {
  const fs::path p(path);
  const std::string name =
      p.stem().string() + "." + tag + "." + std::to_string(::getpid()) + p.extension().string();
  return (p.parent_path() / name).string();
}

Status rename_into(const std::string& from, const std::string& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) {
    fs::remove(from, ec);
    return fail_file(to, "cannot write: " + ec.message());
  }
  return {};
}

// Why a file just written may be broken when the writer (OpenCV) said nothing: a full disk
// ("No space left on device") is the usual cause; "" when the folder has room.
std::string disk_reason(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  struct statvfs st {};
  if (::statvfs(parent.empty() ? "." : parent.c_str(), &st) != 0) return std::strerror(errno);
  const unsigned long long free_bytes = static_cast<unsigned long long>(st.f_bavail) * st.f_frsize;
  return free_bytes < (1ULL << 20) ? std::strerror(ENOSPC) : "";
}

// A written file read back: a video that opens and holds `frames` frames of width x height
// (frames < 0: any number), or (frames 0) an image of that size. Else the error names `path` and
// the reason; `file` is removed.
Status check_written(const std::string& file, const std::string& path, int frames, int width,
                     int height) {
  bool ok = false;
  std::string what;
  try {
    if (frames != 0) {
      cv::VideoCapture capture(file, cv::CAP_FFMPEG);
      cv::Mat first;
      const int count =
          capture.isOpened() ? static_cast<int>(capture.get(cv::CAP_PROP_FRAME_COUNT)) : 0;
      ok = capture.isOpened() && capture.read(first) && first.cols == width &&
           first.rows == height &&
           (frames < 0 ||
            std::abs(count - frames) <= 1);  // a container may count one frame more or less
      what = capture.isOpened() ? "the video has " + std::to_string(count) + " of " +
                                      std::to_string(frames) + " frames"
                                : "the video cannot be read back";
    } else {
      const cv::Mat image = cv::imread(file);
      ok = image.cols == width && image.rows == height;
      what = "the image cannot be read back";
    }
  } catch (const cv::Exception& e) {
    what = std::string("reading it back failed: ") + e.what();
  }
  if (ok) return {};
  std::error_code ec;
  fs::remove(file, ec);
  const std::string reason = disk_reason(path);
  return fail_file(path, "write failed: " + what + (reason.empty() ? "" : " (" + reason + ")"));
}

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The ffmpeg to run: $DANCERL_FFMPEG when set (tests point it at a missing file), else
// ffmpeg from PATH.
std::string ffmpeg_program() {
  const char* env = std::getenv("DANCERL_FFMPEG");
  return env && *env ? env : "ffmpeg";
}

// Runs ffmpeg; returns its exit status, or -1 with errno-like `missing` set when it cannot
// be started at all.
int run_ffmpeg(const std::vector<std::string>& args, bool& missing) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (rc != 0) {
    missing = rc == ENOENT;
    return -1;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

BodyTrack make_track(const motion::Motion& clip, const motion::Skeleton& skeleton, double fps) {
  const bool same_rate = std::abs(clip.fps - fps) < 1e-9;
  const motion::Kinematics kinematics =
      motion::forward_kinematics(same_rate ? clip : motion::resample(clip, fps), skeleton);
  BodyTrack track = make_track(kinematics);
  track.style.height_m = skeleton.height_m;
  return track;
}

BodyTrack make_track(const motion::Kinematics& kinematics) {
  BodyTrack track;
  track.positions = kinematics.positions;
  const int frames = static_cast<int>(kinematics.positions.rows());
  if (kinematics.global_rotations.size() >= static_cast<size_t>(frames) * motion::kNumJoints) {
    track.face_directions.reserve(frames);
    for (int f = 0; f < frames; ++f)
      track.face_directions.push_back(face_direction_at(kinematics, f));
  }
  return track;
}

void draw_labels(cv::Mat& image, std::span<const BodyTrack> tracks) {
  const double scale = 0.7 * image.rows / 480.0;
  const int thickness = std::max(1, static_cast<int>(std::lround(2.5 * scale)));
  for (const BodyTrack& track : tracks) {
    if (track.label.empty()) continue;
    const double side = track.style.offset.x();
    const int centre = side < 0 ? image.cols / 4 : side > 0 ? 3 * image.cols / 4 : image.cols / 2;
    int baseline = 0;
    const cv::Size size = cv::getTextSize(track.label, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline);
    const cv::Point at(std::max(2, centre - size.width / 2), 8 + size.height);
    cv::putText(image, track.label, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(30, 30, 30), thickness + 2,
                cv::LINE_AA);
    cv::putText(image, track.label, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255), thickness,
                cv::LINE_AA);
  }
}

std::vector<BodyInstance> bodies_at(std::span<const BodyTrack> tracks, int frame) {
  std::vector<BodyInstance> bodies;
  bodies.reserve(tracks.size());
  for (const BodyTrack& track : tracks) {
    if (track.frames() == 0) continue;
    const int f = std::clamp(frame, 0, track.frames() - 1);
    BodyInstance body;
    body.pose = pose_at(track.positions, f);
    if (static_cast<int>(track.face_directions.size()) > f)
      body.face_direction = track.face_directions[f];
    body.style = track.style;
    if (static_cast<int>(track.highlighted_parts.size()) > f)
      highlight_parts(body.style, track.highlighted_parts[f], track.highlight_colour);
    bodies.push_back(std::move(body));
  }
  return bodies;
}

Camera TrackCamera::update(std::span<const BodyInstance> bodies) {
  Vec3 pelvis = Vec3::Zero();
  int count = 0;
  for (const BodyInstance& body : bodies) {
    const Vec3 p = body.pose.row(motion::kPelvis).transpose() + body.style.offset;
    if (!p.allFinite()) continue;
    pelvis += p;
    ++count;
  }
  if (count == 0)
    pelvis = Vec3(std::nan(""), 0, 0);  // the follower keeps its position
  else
    pelvis /= count;
  return follower_.update(pelvis, dt_s_);
}

Status check_size(int width, int height) {
  if (width < 16 || height < 16 || width > 4096 || height > 4096)
    return fail("bad image size " + size_text(width, height) +
                ": width and height must be in 16..4096");
  if (width % 2 != 0 || height % 2 != 0)
    return fail("bad image size " + size_text(width, height) + ": width and height must be even");
  return {};
}

int video_frame_count(std::span<const BodyTrack> tracks, const RenderOptions& render,
                      const VideoOptions& video) {
  int frames = 0;
  for (const BodyTrack& track : tracks) frames = std::max(frames, track.frames());
  if (video.seconds)
    frames = std::min(frames, static_cast<int>(std::lround(*video.seconds * render.fps)));
  return std::max(frames, 0);
}

Result<cv::Mat> render_still(std::span<const BodyTrack> tracks, int frame,
                             const RenderOptions& options) {
  if (auto ok = check_size(options.width, options.height); !ok) return std::unexpected(ok.error());
  int frames = 0;
  for (const BodyTrack& track : tracks) frames = std::max(frames, track.frames());
  if (frame < 0 || frame >= frames)
    return fail("frame " + std::to_string(frame) + " is out of range: the clip has " +
                std::to_string(frames) + " frames");
  // The camera of a video at this frame: run the follower over the frames before it.
  TrackCamera camera(options);
  Camera view;
  for (int f = 0; f <= frame; ++f) view = camera.update(bodies_at(tracks, f));
  FrameRenderer renderer(options);
  cv::Mat image = renderer.render(view, bodies_at(tracks, frame)).clone();
  draw_labels(image, tracks);
  return image;
}

Status check_output_kind(const std::string& path, bool still) {
  const std::string ext = lower_extension(path);
  if (still && ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    return fail_file(path, "a still frame is written as .png or .jpg");
  if (!still && ext != ".mp4" && ext != ".avi")
    return fail_file(path, "a video is written as .mp4 (mp4v) or .avi (MJPG)");
  return {};
}

Status write_still(const std::string& path, const cv::Mat& image) {
  if (auto ok = check_output_kind(path, true); !ok) return ok;
  const std::string tmp = temporary_path(path, "tmp");
  bool written = false;
  try {
    written = cv::imwrite(tmp, image);
  } catch (const cv::Exception&) {
    written = false;
  }
  if (!written) {
    std::error_code ec;
    fs::remove(tmp, ec);
    const std::string reason = disk_reason(path);
    return fail_file(path, "cannot write the image (" +
                               (reason.empty() ? "is the folder there and writable?" : reason) +
                               ")");
  }
  if (auto ok = check_written(tmp, path, 0, image.cols, image.rows); !ok) return ok;
  return rename_into(tmp, path);
}

Result<VideoReport> write_video(std::span<const BodyTrack> tracks, const RenderOptions& options,
                                const std::string& path, const VideoOptions& video) {
  const auto start = std::chrono::steady_clock::now();
  if (auto ok = check_size(options.width, options.height); !ok) return std::unexpected(ok.error());
  if (auto ok = check_output_kind(path, false); !ok) return std::unexpected(ok.error());
  const std::string ext = lower_extension(path);
  const int fourcc = ext == ".mp4" ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                                   : cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  if (!video.music_path.empty()) {
    std::error_code ec;
    if (!fs::is_regular_file(video.music_path, ec))
      return fail_file(video.music_path, "no such music file");
  }
  const int frames = video_frame_count(tracks, options, video);
  if (frames == 0) return fail_file(path, "nothing to render: the clip has no frames");

  const std::string silent = temporary_path(path, "video");
  VideoReport report;
  {
    cv::VideoWriter writer;
    try {
      writer.open(silent, cv::CAP_FFMPEG, fourcc, options.fps,
                  cv::Size(options.width, options.height));
    } catch (const cv::Exception&) {
    }
    if (!writer.isOpened()) {
      std::error_code ec;
      fs::remove(silent, ec);
      const std::string reason = disk_reason(path);
      return fail_file(path, "cannot open the video for writing (" +
                                 (reason.empty() ? "is the folder there and writable?" : reason) +
                                 ")");
    }
    FrameRenderer renderer(options);
    TrackCamera camera(options);
    const bool labelled = std::any_of(tracks.begin(), tracks.end(), [](const BodyTrack& t) { return !t.label.empty(); });
    cv::Mat captioned;
    double render_s = 0;
    for (int f = 0; f < frames; ++f) {
      const auto t0 = std::chrono::steady_clock::now();
      const std::vector<BodyInstance> bodies = bodies_at(tracks, f);
      const cv::Mat& image = renderer.render(camera.update(bodies), bodies);
      if (labelled) {
        image.copyTo(captioned);
        draw_labels(captioned, tracks);
      }
      render_s += seconds_since(t0);
      writer.write(labelled ? captioned : image);
    }
    writer.release();
    report.frames = frames;
    report.render_s = render_s;
  }
  std::error_code ec;
  if (!fs::is_regular_file(silent, ec) || fs::file_size(silent, ec) == 0) {
    fs::remove(silent, ec);
    const std::string reason = disk_reason(path);
    return fail_file(
        path, "the video writer produced no file" + (reason.empty() ? "" : " (" + reason + ")"));
  }
  // OpenCV's writer reports no failure of its own (a full disk leaves an MP4 without its
  // index): the file is read back before it counts.
  if (auto ok = check_written(silent, path, frames, options.width, options.height); !ok)
    return std::unexpected(ok.error());

  if (video.music_path.empty()) {
    if (auto ok = rename_into(silent, path); !ok) return std::unexpected(ok.error());
    report.total_s = seconds_since(start);
    return report;
  }

  const std::string muxed = temporary_path(path, "muxed");
  bool missing = false;
  const int status =
      run_ffmpeg({ffmpeg_program(), "-y", "-loglevel", "error", "-i", silent, "-i",
                  video.music_path, "-c:v", "copy", "-c:a", "aac", "-shortest", muxed},
                 missing);
  if (status == 0) {
    // -shortest ends the video with the music: its frames are not counted.
    if (auto ok = check_written(muxed, path, -1, options.width, options.height); !ok) {
      fs::remove(silent, ec);
      return std::unexpected(ok.error());
    }
    fs::remove(silent, ec);
    if (auto ok = rename_into(muxed, path); !ok) return std::unexpected(ok.error());
    report.music_muxed = true;
  } else {
    fs::remove(muxed, ec);
    if (auto ok = rename_into(silent, path); !ok) return std::unexpected(ok.error());
    report.mux_failed = !missing;
    report.warning = missing ? ffmpeg_program() + " not found: wrote " + path +
                                   " without music (install ffmpeg to mux " + video.music_path + ")"
                             : ffmpeg_program() + " failed (status " + std::to_string(status) +
                                   ") to mux " + video.music_path + ": wrote " + path +
                                   " without music";
  }
  report.total_s = seconds_since(start);
  return report;
}

}  // namespace dancerl::render
