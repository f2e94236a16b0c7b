// Does the base model dance? On held-out test music
// (the corpus's test split), 5 s samples of a checkpoint against the corpus's own test clips:
//   mean foot height   mean z (m) of the 4 foot joints (L/R ankle, L/R foot) over frames
//   mean joint speed   mean |p_j[t+1] - p_j[t]| * 30 (m/s) over the 24 joints and frames
//   contact ratio      share of (frame, foot joint) in contact: moving < 0.01 m to the next
//                      frame (core/motion foot_contacts, on the FK positions, not on the
//                      predicted contact channels)
// each "within 25%" when |samples / corpus - 1| <= 0.25; and the beat alignment (BAS,
// core/metrics/beat_alignment.hpp) of the samples with their music's beats against that of
// the same samples shifted by half a beat (the music's beats moved by half a beat period,
// which is the motion moved by half a beat against the music). The corpus clips' own BAS
// and shifted BAS are printed for scale.
//
//   base_model_stats --ckpt FILE --corpus DIR [--samples 128] [--seed 1] [--threads 2]
//                    [--steps 50] [--guidance 2] [--eta 1] [--ground-truth 1] [--split test]
// --eta 1 is what EDGE and the RL loop sample with; 0 is deterministic DDIM.
// --samples: the samples are drawn for windows spread evenly over the test windows (884 of
// the default corpus), so few samples see few windows of few clips: 16 covered 16 windows
// whose own corpus joint speed was 1.07 of the whole test split's (`--ground-truth 1
// --samples 16`), and three seeds of 16 samples read 0.72-0.74 of the corpus's joint speed
// where 128 samples read 0.755-0.782 on five seeds (models/base-small.ckpt). 128 (~50 s
// on 2 threads) is the default; the ground-truth self-check then reads 1.00.
// --ground-truth 1 checks the tool itself: the "samples" are then the corpus windows the
// samples would be drawn for, normalized and denormalized like the model's output and
// measured by the same code, so every ratio must be ~1.
// --split train measures the same on the training music against the training clips (does
// the model dance slower than its own data, or only on music it has not heard?).
// Exit code 0 when all four checks hold, 3 when one fails, 1 on bad input.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/diffusion/checkpoint.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/metrics/beat_alignment.hpp"
#include "core/motion/edge_frame.hpp"
#include "core/motion/fk.hpp"
#include "core/motion/skeleton.hpp"
#include "core/nn/thread_pool.hpp"
#include "storage/corpus/dataset.hpp"

namespace {

using namespace dancerl;
using motion::RowMatrixXd;

constexpr int kFootJoints[] = {7, 8, 10, 11};
constexpr double kFps = 30.0;

struct Stats {
  double foot_height = 0, joint_speed = 0, contact_ratio = 0, bas = 0, bas_shifted = 0;
  double root_speed = 0, pose_speed = 0;  // the pelvis's speed; the joints' relative to it
  int clips = 0, bas_clips = 0;
  void add(const Stats& s) {
    foot_height += s.foot_height;
    joint_speed += s.joint_speed;
    root_speed += s.root_speed;
    pose_speed += s.pose_speed;
    contact_ratio += s.contact_ratio;
    clips += 1;
    if (s.bas_clips > 0) {
      bas += s.bas;
      bas_shifted += s.bas_shifted;
      bas_clips += 1;
    }
  }
  Stats mean() const {
    Stats m = *this;
    const double n = std::max(1, clips), b = std::max(1, bas_clips);
    m.foot_height /= n;
    m.joint_speed /= n;
    m.root_speed /= n;
    m.pose_speed /= n;
    m.contact_ratio /= n;
    m.bas /= b;
    m.bas_shifted /= b;
    return m;
  }
};

// Statistics of one clip given its world positions (frames x 72) and its music beats.
Stats clip_stats(const RowMatrixXd& positions, const std::vector<int>& beats,
                 int half_beat_frames) {
  Stats s;
  const Eigen::Index frames = positions.rows();
  for (const int j : kFootJoints) s.foot_height += positions.col(3 * j + 2).mean();
  s.foot_height /= 4.0;
  const std::vector<double> speed = metrics::mean_joint_speed(positions);
  for (const double v : speed) s.joint_speed += v;
  s.joint_speed *= kFps / static_cast<double>(speed.size());
  s.contact_ratio = motion::foot_contacts(positions).mean();
  // Where the speed is: the pelvis's own, and the other 23 joints' relative to the pelvis's
  // position (mean_joint_speed averages 24 joints, the pelvis's 0 among them).
  RowMatrixXd relative = positions;
  for (int j = 0; j < motion::kNumJoints; ++j) relative.middleCols(3 * j, 3) -= positions.leftCols(3);
  for (const double v : metrics::mean_joint_speed(relative))
    s.pose_speed += v * motion::kNumJoints / (motion::kNumJoints - 1.0);
  for (Eigen::Index f = 0; f + 1 < frames; ++f)
    s.root_speed += (positions.block<1, 3>(f + 1, 0) - positions.block<1, 3>(f, 0)).norm();
  s.root_speed *= kFps / static_cast<double>(speed.size());
  s.pose_speed *= kFps / static_cast<double>(speed.size());
  std::vector<int> shifted;
  for (const int b : beats)
    if (b + half_beat_frames < frames - 1) shifted.push_back(b + half_beat_frames);
  const auto bas = metrics::beat_alignment_score(positions, beats);
  const auto bas_shifted = metrics::beat_alignment_score(positions, shifted);
  if (bas && bas_shifted) {
    s.bas = *bas;
    s.bas_shifted = *bas_shifted;
    s.bas_clips = 1;
  }
  return s;
}

// The music beats (frames) inside [start, start + frames), relative to start.
std::vector<int> window_beats(const corpus::TrackInfo& track, int start, int frames) {
  std::vector<int> out;
  for (const int b : metrics::beat_frames_from_times(track.beat_times_s, kFps))
    if (b >= start && b < start + frames) out.push_back(b - start);
  return out;
}

int half_beat(const corpus::TrackInfo& track) {
  return static_cast<int>(std::lround(0.5 * 60.0 / track.bpm * kFps));
}

struct Options {
  std::string checkpoint, corpus;
  int samples = 128;
  uint64_t seed = 1;
  int threads = 2;
  int steps = 50;
  double guidance = 2.0;
  double eta = 1.0;
  bool ground_truth = false;
  corpus::Split split = corpus::Split::kTest;
};

int error_exit(const std::string& message) {
  std::fprintf(stderr, "base_model_stats: error: %s\n", message.c_str());
  return 1;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--ckpt")
      o.checkpoint = value;
    else if (key == "--corpus")
      o.corpus = value;
    else if (key == "--samples")
      o.samples = std::atoi(value.c_str());
    else if (key == "--seed")
      o.seed = std::strtoull(value.c_str(), nullptr, 10);
    else if (key == "--threads")
      o.threads = std::atoi(value.c_str());
    else if (key == "--steps")
      o.steps = std::atoi(value.c_str());
    else if (key == "--guidance")
      o.guidance = std::atof(value.c_str());
    else if (key == "--eta")
      o.eta = std::atof(value.c_str());
    else if (key == "--ground-truth")
      o.ground_truth = value == "1";
    else if (key == "--split" && (value == "test" || value == "train"))
      o.split = value == "test" ? corpus::Split::kTest : corpus::Split::kTrain;
    else
      return false;
  }
  return argc % 2 == 1 && !o.checkpoint.empty() && !o.corpus.empty() && o.samples > 0 &&
         o.threads > 0 && o.eta <= 1 &&
         diffusion::check_sampler_config({.steps = o.steps, .eta = o.eta, .guidance = o.guidance});
}

void print_row(const char* name, double corpus, double samples, bool check, bool* all) {
  const double ratio = corpus != 0 ? samples / corpus : 0;
  const bool ok = std::abs(ratio - 1.0) <= 0.25;
  if (check) *all = *all && ok;
  std::printf("%-22s %10.4f %10.4f %8.3f  %s\n", name, corpus, samples, ratio,
              check ? (ok ? "within 25%" : "NOT within 25%") : "");
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) {
    std::fprintf(stderr,
                 "usage: base_model_stats --ckpt FILE --corpus DIR [--samples 128] [--seed 1] "
                 "[--threads 2] [--steps 50] [--guidance 2] [--eta 1] [--ground-truth 1] "
                 "[--split test|train]\n");
    return 1;
  }
  const auto start_time = std::chrono::steady_clock::now();
  const auto ck = diffusion::load_checkpoint(o.checkpoint);
  if (!ck) return error_exit(ck.error().message);
  const auto corpus = corpus::load_corpus(o.corpus);
  if (!corpus) return error_exit(corpus.error().message);
  corpus::WindowOptions windows;
  windows.window_frames = static_cast<int>(ck->config.frames);
  const auto test = corpus::load_dataset(*corpus, o.split, windows);
  if (!test) return error_exit(test.error().message);
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  const Eigen::Index frames = ck->config.frames;

  // The corpus side: every test window of every test clip.
  Stats reference;
  for (const corpus::DatasetWindow& w : test->windows) {
    const corpus::ClipData& clip = test->clips[static_cast<size_t>(w.clip)];
    const corpus::TrackInfo& track =
        corpus->tracks[static_cast<size_t>(test->tracks[static_cast<size_t>(clip.track)].track)];
    const RowMatrixXd window = clip.frames.middleRows(w.start_frame, frames);
    const RowMatrixXd positions =
        motion::joint_positions(motion::decode(window, kFps).motion, skeleton);
    reference.add(clip_stats(
        positions, window_beats(track, w.start_frame, static_cast<int>(frames)), half_beat(track)));
  }

  // The model side: `samples` windows spread evenly over the test windows, one dance each,
  // all in one batch.
  const size_t n = std::min(static_cast<size_t>(o.samples), test->windows.size());
  std::vector<size_t> picks;
  for (size_t i = 0; i < n; ++i) picks.push_back(i * test->windows.size() / n);
  nn::Matrix<float> music(static_cast<Eigen::Index>(n) * frames, music::kFeatureDim);
  for (size_t i = 0; i < n; ++i) {
    const corpus::DatasetWindow& w = test->windows[picks[i]];
    const corpus::ClipData& clip = test->clips[static_cast<size_t>(w.clip)];
    const auto& features = test->tracks[static_cast<size_t>(clip.track)].features;
    const nn::Matrix<float> raw = features.middleRows(w.start_frame, frames);
    music.middleRows(static_cast<Eigen::Index>(i) * frames, frames) =
        diffusion::music_input(*ck, raw);
  }
  if (!music.allFinite()) return error_exit("the test music features are not finite");
  nn::Matrix<float> x0_hat;  // (n*F x 151) normalized
  if (o.ground_truth) {
    x0_hat.resize(static_cast<Eigen::Index>(n) * frames, motion::kEdgeFrameSize);
    for (size_t i = 0; i < n; ++i) {
      const corpus::DatasetWindow& w = test->windows[picks[i]];
      const RowMatrixXd window =
          test->clips[static_cast<size_t>(w.clip)].frames.middleRows(w.start_frame, frames);
      x0_hat.middleRows(static_cast<Eigen::Index>(i) * frames, frames) =
          ck->normalizer.normalize(window).cast<float>();
    }
  } else {
    const diffusion::Denoiser<float> model(ck->config);
    nn::ThreadPool pool(o.threads);
    diffusion::Sampler<float> sampler(model, pool,
                                      {.steps = o.steps, .eta = o.eta, .guidance = o.guidance});
    x0_hat =
        sampler.sample(ck->inference_params(), music, o.seed, {.record_latents = false}).x0_hat;
  }
  const RowMatrixXd generated = ck->normalizer.denormalize(RowMatrixXd(x0_hat.cast<double>()));
  Stats model_stats;
  double predicted_contacts = 0;
  std::vector<double> bas_gain;  // per sample with beats: BAS minus the half-beat-shifted BAS
  for (size_t i = 0; i < n; ++i) {
    const corpus::DatasetWindow& w = test->windows[picks[i]];
    const corpus::ClipData& clip = test->clips[static_cast<size_t>(w.clip)];
    const corpus::TrackInfo& track =
        corpus->tracks[static_cast<size_t>(test->tracks[static_cast<size_t>(clip.track)].track)];
    const RowMatrixXd window = generated.middleRows(static_cast<Eigen::Index>(i) * frames, frames);
    if (!window.allFinite()) return error_exit("sample " + std::to_string(i) + " is not finite");
    const motion::DecodedFrames decoded = motion::decode(window, kFps);
    predicted_contacts += (decoded.contacts.array() > 0.5).cast<double>().mean();
    const RowMatrixXd positions = motion::joint_positions(decoded.motion, skeleton);
    const Stats one =
        clip_stats(positions, window_beats(track, w.start_frame, static_cast<int>(frames)), half_beat(track));
    if (one.bas_clips > 0) bas_gain.push_back(one.bas - one.bas_shifted);
    model_stats.add(one);
  }
  const Stats c = reference.mean(), m = model_stats.mean();
  const char* split_name = o.split == corpus::Split::kTest ? "test" : "training";

  std::printf("checkpoint %s: step %lld, %s\n", o.checkpoint.c_str(),
              static_cast<long long>(ck->state.step), diffusion::describe(ck->config).c_str());
  std::printf(
      "corpus %s: %zu %s windows of %zu %s clips; %zu samples of %lld frames, "
      "%d DDIM steps, guidance %.2g, eta %.2g, seed %llu%s\n\n",
      o.corpus.c_str(), test->windows.size(), split_name, test->clips.size(), split_name, n, static_cast<long long>(frames),
      o.steps, o.guidance, o.eta, static_cast<unsigned long long>(o.seed),
      o.ground_truth ? "; GROUND TRUTH as samples (self-check)" : "");
  std::printf("%-22s %10s %10s %8s\n", "", "corpus", "samples", "ratio");
  bool all = true;
  print_row("mean foot height (m)", c.foot_height, m.foot_height, true, &all);
  print_row("mean joint speed (m/s)", c.joint_speed, m.joint_speed, true, &all);
  print_row("  pelvis speed", c.root_speed, m.root_speed, false, &all);
  print_row("  joints rel. pelvis", c.pose_speed, m.pose_speed, false, &all);
  print_row("contact ratio", c.contact_ratio, m.contact_ratio, true, &all);
  std::printf("%-22s %10s %10.4f %8s  (predicted contact channels > 0.5)\n", "", "",
              predicted_contacts / static_cast<double>(n), "");
  const bool aligned = m.bas > m.bas_shifted;
  std::printf("%-22s %10.4f %10.4f\n", "BAS", c.bas, m.bas);
  std::printf("%-22s %10.4f %10.4f\n", "BAS, half a beat off", c.bas_shifted, m.bas_shifted);
  std::printf("samples' BAS %s than shifted by half a beat (%d of %zu samples had beats)\n",
              aligned ? "HIGHER" : "NOT higher", m.bas_clips, n);
  if (bas_gain.size() > 1) {  // the same comparison sample by sample, for its spread
    const double count = static_cast<double>(bas_gain.size());
    double mean = 0, var = 0;
    for (const double g : bas_gain) mean += g / count;
    for (const double g : bas_gain) var += (g - mean) * (g - mean) / (count - 1);
    const auto higher = std::count_if(bas_gain.begin(), bas_gain.end(), [](double g) { return g > 0; });
    std::printf("  per sample: higher in %td of %zu, mean difference %+.4f (paired t %+.1f)\n",
                higher, bas_gain.size(), mean, var > 0 ? mean / std::sqrt(var / count) : 0.0);
  }
  all = all && aligned;
  std::printf("\n%s (%.1f s)\n",
              all ? "base model dances: all four checks hold" : "base model: a check FAILS",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count());
  return all ? 0 : 3;
}
