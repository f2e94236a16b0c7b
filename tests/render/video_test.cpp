// Videos and stills on disk: frame count and size read back with cv::VideoCapture, the
// music muxed in by ffmpeg (or a warning when there is none), and the errors.

#include "core/render/video.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <vector>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "core/motion/fk.hpp"
#include "tests/render/pixels.hpp"

namespace dancerl::render {
namespace {

namespace fs = std::filesystem;

class Video : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dancerl_render_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // A 2 s clip: the arms wave and the root sways.
  static BodyTrack two_second_track() {
    const motion::Skeleton skeleton = motion::make_skeleton(1.70);
    motion::Motion clip = motion::rest_motion(60, skeleton);
    for (int f = 0; f < 60; ++f) {
      const double phase = 2 * std::numbers::pi * f / 30.0;
      clip.root_position(f, 0) = 0.2 * std::sin(phase);
      clip.set_rotation(f, motion::kLeftShoulder, {0, -0.8 * std::sin(phase), 0});
      clip.set_rotation(f, motion::kRightShoulder, {0, 0.8 * std::sin(phase), 0});
    }
    return make_track(clip, skeleton, 30.0);
  }

  // A mono 16-bit PCM WAV of a 440 Hz tone.
  void write_wav(const std::string& file, double seconds) const {
    const int rate = 16000, n = static_cast<int>(seconds * rate);
    std::ofstream out(file, std::ios::binary);
    auto u32 = [&](uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
    auto u16 = [&](uint16_t v) { out.write(reinterpret_cast<const char*>(&v), 2); };
    out.write("RIFF", 4);
    u32(36 + 2 * n);
    out.write("WAVEfmt ", 8);
    u32(16);
    u16(1);
    u16(1);
    u32(rate);
    u32(2 * rate);
    u16(2);
    u16(16);
    out.write("data", 4);
    u32(2 * n);
    for (int i = 0; i < n; ++i)
      u16(static_cast<uint16_t>(static_cast<int16_t>(8000 * std::sin(2 * M_PI * 440 * i / rate))));
  }

  static int count_frames(const std::string& file, cv::Size& size) {
    cv::VideoCapture capture(file);
    if (!capture.isOpened()) return -1;
    int frames = 0;
    cv::Mat frame;
    while (capture.read(frame)) {
      size = frame.size();
      ++frames;
    }
    return frames;
  }

  // Small frames keep the tests fast; the default size is checked once.
  static RenderOptions small() {
    RenderOptions options;
    options.width = 320;
    options.height = 240;
    return options;
  }

  fs::path dir_;
};

TEST_F(Video, WritesTwoSecondsAsSixtyFramesOfTheRightSize) {
  const BodyTrack track = two_second_track();
  const auto report = write_video(std::span(&track, 1), small(), path("clip.mp4"), {});
  ASSERT_TRUE(report.has_value()) << report.error().message;
  EXPECT_EQ(report->frames, 60);
  EXPECT_FALSE(report->music_muxed);
  cv::Size size;
  EXPECT_EQ(count_frames(path("clip.mp4"), size), 60);
  EXPECT_EQ(size, cv::Size(320, 240));
  // Nothing but the video is left in the folder (the temporary file was renamed).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(Video, WritesMjpgAviWithSizeAndSecondsLimit) {
  const BodyTrack track = two_second_track();
  RenderOptions options;
  options.width = 160;
  options.height = 120;
  VideoOptions video;
  video.seconds = 1.0;
  const auto report = write_video(std::span(&track, 1), options, path("clip.avi"), video);
  ASSERT_TRUE(report.has_value()) << report.error().message;
  cv::Size size;
  EXPECT_EQ(count_frames(path("clip.avi"), size), 30);
  EXPECT_EQ(size, cv::Size(160, 120));
}

TEST_F(Video, MuxesTheMusicWithFfmpeg) {
  const BodyTrack track = two_second_track();
  write_wav(path("music.wav"), 3.0);
  VideoOptions video;
  video.music_path = path("music.wav");
  video.seconds = 1.0;
  const auto report = write_video(std::span(&track, 1), small(), path("clip.mp4"), video);
  ASSERT_TRUE(report.has_value()) << report.error().message;
  EXPECT_TRUE(report->music_muxed) << report->warning;
  EXPECT_TRUE(report->warning.empty());
  cv::Size size;
  EXPECT_EQ(count_frames(path("clip.mp4"), size), 30);  // -shortest: the video's length
  // Only the final file and the music are left.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);
}

TEST_F(Video, WithoutFfmpegKeepsTheSilentVideoAndSaysSo) {
  const BodyTrack track = two_second_track();
  write_wav(path("music.wav"), 1.0);
  VideoOptions video;
  video.music_path = path("music.wav");
  video.seconds = 0.5;
  ::setenv("DANCERL_FFMPEG", path("no-such-ffmpeg").c_str(), 1);
  const auto report = write_video(std::span(&track, 1), small(), path("clip.mp4"), video);
  ::unsetenv("DANCERL_FFMPEG");
  ASSERT_TRUE(report.has_value()) << report.error().message;
  EXPECT_FALSE(report->music_muxed);
  EXPECT_FALSE(report->mux_failed);
  EXPECT_NE(report->warning.find("not found"), std::string::npos) << report->warning;
  cv::Size size;
  EXPECT_EQ(count_frames(path("clip.mp4"), size), 15);
}

TEST_F(Video, StillMatchesTheVideoCameraAndIsWrittenAsPng) {
  const BodyTrack track = two_second_track();
  const auto still = render_still(std::span(&track, 1), 45, {});
  ASSERT_TRUE(still.has_value()) << still.error().message;
  ASSERT_TRUE(write_still(path("frame.png"), *still).has_value());
  const cv::Mat read = cv::imread(path("frame.png"));
  ASSERT_EQ(read.size(), cv::Size(640, 480));
  EXPECT_EQ(cv::norm(read, *still, cv::NORM_INF), 0);
  EXPECT_GT(testing::body_pixels(read).count, 5000);
  // The still of frame 45 is the frame a video shows there (same camera path).
  FrameRenderer renderer({});
  TrackCamera camera({});
  cv::Mat frame45;
  for (int f = 0; f <= 45; ++f) {
    const auto bodies = bodies_at(std::span(&track, 1), f);
    const Camera view = camera.update(bodies);
    if (f == 45) frame45 = renderer.render(view, bodies).clone();
  }
  EXPECT_EQ(cv::norm(frame45, *still, cv::NORM_INF), 0);
}

TEST_F(Video, HighlightedPartsFollowTheirFrames) {
  BodyTrack track = two_second_track();
  track.highlighted_parts.assign(60, 0);
  track.highlighted_parts[10] = 1u << motion::kLeftElbow;  // the left forearm, frame 10 only
  auto red_pixels = [](const cv::Mat& image) {
    int n = 0;
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x) {
        const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
        n += p[2] > 120 && p[2] > 2 * p[1] && p[2] > 2 * p[0];
      }
    return n;
  };
  EXPECT_GT(red_pixels(*render_still(std::span(&track, 1), 10, {})), 150);
  EXPECT_EQ(red_pixels(*render_still(std::span(&track, 1), 11, {})), 0);
}

TEST_F(Video, LabelsAreWrittenAboveTheirSideOnly) {
  BodyTrack left = two_second_track(), right = two_second_track();
  left.style.offset = Vec3(-0.9, 0, 0);
  right.style.offset = Vec3(0.9, 0, 0);
  const std::vector<BodyTrack> plain{left, right};
  left.label = "base";
  const std::vector<BodyTrack> labelled{left, right};
  const cv::Mat a = *render_still(plain, 20, {}), b = *render_still(labelled, 20, {});
  // White caption pixels in the top strip: none without a label, some above the left body.
  auto white = [](const cv::Mat& image, int x0, int x1) {
    int n = 0;
    for (int y = 0; y < 40; ++y)
      for (int x = x0; x < x1; ++x) {
        const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
        n += p[0] > 230 && p[1] > 230 && p[2] > 230;
      }
    return n;
  };
  EXPECT_EQ(white(a, 0, 640), 0);
  EXPECT_GT(white(b, 0, 320), 20);
  EXPECT_EQ(white(b, 320, 640), 0);
  // Below the caption the picture is unchanged.
  EXPECT_EQ(cv::norm(a.rowRange(60, 480), b.rowRange(60, 480), cv::NORM_INF), 0);
}

TEST_F(Video, RejectsBadOutputsSizesAndFrames) {
  const BodyTrack track = two_second_track();
  const auto tracks = std::span(&track, 1);
  const auto bad_ext = write_video(tracks, {}, path("clip.mkv"), {});
  ASSERT_FALSE(bad_ext.has_value());
  EXPECT_NE(bad_ext.error().message.find(".mp4"), std::string::npos);

  const auto no_dir = write_video(tracks, {}, path("missing/dir/clip.mp4"), {});
  ASSERT_FALSE(no_dir.has_value());
  EXPECT_NE(no_dir.error().message.find("missing/dir/clip.mp4"), std::string::npos);

  RenderOptions odd;
  odd.width = 641;
  EXPECT_FALSE(write_video(tracks, odd, path("clip.mp4"), {}).has_value());
  RenderOptions tiny;
  tiny.height = 4;
  EXPECT_FALSE(render_still(tracks, 0, tiny).has_value());

  EXPECT_FALSE(render_still(tracks, 60, {}).has_value());
  EXPECT_FALSE(render_still(tracks, -1, {}).has_value());

  VideoOptions no_music;
  no_music.music_path = path("missing.wav");
  const auto missing = write_video(tracks, {}, path("clip.mp4"), no_music);
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.error().message.find("missing.wav"), std::string::npos);

  const cv::Mat image(32, 32, CV_8UC3, cv::Scalar(0));
  EXPECT_FALSE(write_still(path("missing/frame.png"), image).has_value());
  EXPECT_FALSE(write_still(path("frame.bmp"), image).has_value());
  // Nothing half-written was left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 0);
}

}  // namespace
}  // namespace dancerl::render
