// `dancerl policy train`: trains the imitation policy (PPO with AMP's motion prior) on the
// corpus's clean training clips in one process, resumable bit for bit; `dancerl policy
// eval`: the held-out tracking evaluation of a policy file against the PD tracker;
// `dancerl policy plot`: a run's training curve as a PNG.

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "cli/command.hpp"
#include "core/common/binary_io.hpp"
#include "core/common/progress.hpp"
#include "core/control/policy_file.hpp"
#include "core/control/training_state.hpp"
#include "core/physics/humanoid.hpp"
#include "core/physics/tracking_imitator.hpp"
#include "core/policy/evaluation.hpp"
#include "core/policy/policy_imitator.hpp"
#include "core/policy/serial_trainer.hpp"
#include "plot/plot.hpp"
#include "storage/corpus/references.hpp"

namespace dancerl::cli {
namespace {

namespace fs = std::filesystem;
using nn::Index;
using nn::Matrix;

std::atomic<bool> g_policy_stop{false};
extern "C" void on_policy_signal(int) {
  g_policy_stop.store(true);
}

struct TrainArgs {
  std::string corpus = "corpus";
  std::string out = "runs/policy";
  int iterations = 100;
  bool resume = false;
  int rollouts = 8;
  int steps = 1024;
  int episode_steps = 300;
  int threads = 2;
  uint64_t seed = 1;
  int checkpoint_every = 5;
  int eval_every = 10;
  int eval_windows = 32;
  double style_weight = 0.5;
  double policy_lr = 5e-5;
  bool no_amp = false;
  bool no_root_pd = false;
  bool tiny = false;
  std::string init;       // a policy file whose weights and normalizer a new run starts from
  double physics_hz = 0;  // 0: the environment's default for a new run, the state's on --resume
  double residual_force_max_bw = 0;  // as physics_hz: F_max / body weight
};

struct Corpora {
  policy::ReferenceSet train;
  std::vector<motion::Motion> held_out;  // evaluation windows of the test split
};

Result<Corpora> load_corpora(const std::string& dir, int eval_windows) {
  auto corpus = corpus::load_corpus(dir);
  if (!corpus) return std::unexpected(corpus.error());
  auto train = corpus::load_references(*corpus, corpus::Split::kTrain);
  if (!train) return std::unexpected(train.error());
  auto test = corpus::load_references(*corpus, corpus::Split::kTest);
  if (!test) return std::unexpected(test.error());
  Corpora c;
  c.train = std::move(*train);
  auto windows = policy::evaluation_windows(test->clips, 150, 150);
  // A fixed, evenly spread subset: every k-th window.
  const size_t n = std::min(windows.size(), static_cast<size_t>(std::max(1, eval_windows)));
  for (size_t i = 0; i < n; ++i) c.held_out.push_back(windows[i * windows.size() / n]);
  return c;
}

void write_csv_header(std::ofstream& csv) {
  csv << "iteration,steps,wall_s,episodes,falls,mean_episode_length,mean_goal_return,"
         "mean_r_goal,mean_r_style,mean_reward,policy_loss,value_loss,entropy,approx_kl,"
         "clip_fraction,grad_norm,disc_loss,disc_gradient_penalty,disc_real,disc_fake,"
         "disc_accuracy,steps_per_s,eval_r_imit,eval_falls,eval_body_error_cm\n";
}

std::string progress_detail(const policy::IterationStats& s, double steps_per_s) {
  char line[320];
  std::snprintf(
      line, sizeof line,
      "r_G %.3f r_S %.3f ep_len %.0f falls %d kl %.4f clip %.2f D %+.2f/%+.2f %.0f steps/s",
      s.mean_goal_reward, s.mean_style_reward, s.mean_episode_length, s.falls, s.ppo.approx_kl,
      s.ppo.clip_fraction, s.disc ? s.disc->real_mean : 0.0, s.disc ? s.disc->fake_mean : 0.0,
      steps_per_s);
  return line;
}

// A new run's state, or the saved one with --resume (checked against the environment).
// On --resume the physics rate and the residual bounds are the state's (a run keeps its
// dynamics; other dynamics are a new run with --init).
Result<control::TrainingState> start_state(const TrainArgs& args, const std::string& state_path,
                                           physics::TrackingEnvConfig& env_config,
                                           const policy::ReferenceSet& train,
                                           const Matrix<float>& real) {
  if (args.resume) {
    auto state = control::load_training_state(state_path);
    if (!state) return state;
    if (auto s = policy::take_state_dynamics(*state, args.physics_hz, args.residual_force_max_bw,
                                             env_config, state_path);
        !s)
      return std::unexpected(s.error());
    if (auto s = policy::check_state_environment(*state, env_config, train.height_m, state_path);
        !s)
      return std::unexpected(s.error());
    return state;
  }
  if (fs::exists(state_path))
    return fail_file(state_path, "exists: continue it with --resume, or choose another --out");
  policy::NetworkConfig networks;
  if (args.tiny) networks = policy::tiny_networks();
  if (args.no_amp) networks.disc_hidden.clear();
  auto state = policy::new_training_state(networks, env_config, train, real, args.seed);
  if (!state || args.init.empty()) return state;
  auto model = control::load_policy_model(args.init);
  if (!model) return std::unexpected(model.error());
  if (auto s = policy::start_from_model(*state, *model, args.init); !s)
    return std::unexpected(s.error());
  return state;
}

int run_train(const TrainArgs& args) {
  std::signal(SIGINT, on_policy_signal);
  std::signal(SIGTERM, on_policy_signal);
  auto corpora = load_corpora(args.corpus, args.eval_windows);
  if (!corpora) return report(corpora.error());
  auto real = policy::reference_transitions(corpora->train);
  if (!real) return report(real.error());
  physics::TrackingEnvConfig env_config;
  env_config.root_pd = !args.no_root_pd;
  env_config =
      policy::with_requested_dynamics(env_config, args.physics_hz, args.residual_force_max_bw);
  std::error_code ec;
  fs::create_directories(args.out, ec);
  if (ec) return report(Error{args.out + ": cannot create the folder (" + ec.message() + ")"});
  const std::string state_path = args.out + "/policy.state",
                    model_path = args.out + "/policy.model";
  auto state = start_state(args, state_path, env_config, corpora->train, *real);
  if (!state) return report(state.error());
  const std::string csv_path = args.out + "/curve.csv";
  const bool new_csv = !args.resume || !fs::exists(csv_path);
  std::ofstream csv(csv_path, new_csv ? std::ios::trunc : std::ios::app);
  if (!csv) return report(Error{csv_path + ": cannot open for writing"});
  if (new_csv) write_csv_header(csv);

  policy::SerialTrainerOptions options;
  options.iterations = args.iterations;
  options.rollouts_per_iteration = args.rollouts;
  options.rollout.steps = args.steps;
  options.rollout.max_episode_steps = args.episode_steps;
  options.threads = args.threads;
  options.trainer.style_weight = args.no_amp ? 0.0 : args.style_weight;
  options.trainer.goal_weight = args.no_amp ? 1.0 : 1.0 - args.style_weight;
  options.trainer.ppo.policy_adam.learning_rate = args.policy_lr;
  if (args.tiny) policy::use_tiny_batches(options.trainer);
  const motion::Skeleton skeleton = motion::make_skeleton(corpora->train.height_m);
  policy::RunInfo totals = policy::run_info_from_bytes(state->extra);
  if (totals.run_id.empty()) totals.run_id = fs::path(args.out).filename().string();
  const int64_t first = state->iteration;
  std::printf(
      "policy train: %zu training clips, %lld reference transitions, %zu held-out windows; "
      "iteration %lld -> %d, %d x %d steps per iteration, %g Hz physics, residual force at most "
      "%g x body weight\n",
      corpora->train.size(), static_cast<long long>(real->rows()), corpora->held_out.size(),
      static_cast<long long>(first), args.iterations, args.rollouts, args.steps,
      env_config.physics_hz, env_config.residual_force_max_bw);
  std::fflush(stdout);
  Progress progress("policy", static_cast<size_t>(std::max<int64_t>(1, args.iterations - first)),
                    0.0);
  auto save = [&](const control::TrainingState& s) -> Status {
    if (auto w = control::save_training_state(state_path, s); !w) return w;
    return control::save_policy_model(model_path, s.policy_model());
  };
  auto observe = [&](const policy::IterationStats& s, control::TrainingState& st) -> Status {
    const double wall = s.wall_seconds;
    totals.steps += s.steps;
    totals.wall_s += wall;
    st.extra = policy::run_info_to_bytes(totals);
    std::string eval_cols = ",,,";
    if (args.eval_every > 0 && st.iteration % args.eval_every == 0) {
      auto imitator =
          policy::PolicyImitator::create(st.policy_model(), skeleton, env_config, model_path);
      if (!imitator) return std::unexpected(imitator.error());
      auto e = policy::evaluate_tracking(**imitator, corpora->held_out, skeleton, args.threads);
      if (!e) return std::unexpected(e.error());
      char cols[96];
      std::snprintf(cols, sizeof cols, ",%.5f,%d,%.3f", e->mean_r_imit, e->falls,
                    e->mean_body_error_cm);
      eval_cols = cols;
      std::printf(
          "\nheld-out after iteration %lld: r_imit %.4f, falls %d of %d, body error %.2f cm\n",
          static_cast<long long>(st.iteration), e->mean_r_imit, e->falls, e->windows,
          e->mean_body_error_cm);
      std::fflush(stdout);
    }
    const double sps = s.steps / std::max(1e-9, wall);
    csv << s.iteration << ',' << totals.steps << ',' << totals.wall_s << ',' << s.episodes << ','
        << s.falls << ',' << s.mean_episode_length << ',' << s.mean_goal_return << ','
        << s.mean_goal_reward << ',' << s.mean_style_reward << ',' << s.mean_reward << ','
        << s.ppo.policy_loss << ',' << s.ppo.value_loss << ',' << s.ppo.entropy << ','
        << s.ppo.approx_kl << ',' << s.ppo.clip_fraction << ',' << s.ppo.grad_norm << ','
        << (s.disc ? s.disc->loss : 0) << ',' << (s.disc ? s.disc->gradient_penalty : 0) << ','
        << (s.disc ? s.disc->real_mean : 0) << ',' << (s.disc ? s.disc->fake_mean : 0) << ','
        << (s.disc ? s.disc->accuracy : 0) << ',' << sps << eval_cols << '\n';
    csv.flush();
    progress.update(static_cast<size_t>(st.iteration - first), progress_detail(s, sps));
    if (args.checkpoint_every > 0 && st.iteration % args.checkpoint_every == 0) return save(st);
    return {};
  };
  auto trained = policy::train_serial(options, *state, env_config, corpora->train, *real,
                                      g_policy_stop, observe);
  if (auto s = save(*state); !s) return report(s.error());
  if (!trained) return report(trained.error());
  if (g_policy_stop.load())
    progress.stop("stopped");
  else
    progress.finish();
  std::printf("policy train: iteration %lld, %lld steps in %.0f s; %s and %s\n",
              static_cast<long long>(state->iteration), static_cast<long long>(totals.steps),
              totals.wall_s, state_path.c_str(), model_path.c_str());
  return 0;
}

struct EvalArgs {
  std::string model;
  std::string corpus = "corpus";
  int windows = 32;
  int threads = 2;
};

int run_eval(const EvalArgs& args) {
  auto corpora = load_corpora(args.corpus, args.windows);
  if (!corpora) return report(corpora.error());
  const motion::Skeleton skeleton = motion::make_skeleton(corpora->train.height_m);
  auto print = [](const char* name, const policy::TrackingEvaluation& e) {
    std::printf("  %-28s r_imit %.4f  falls %3d of %d  body error %6.2f cm  (%.1f s)\n", name,
                e.mean_r_imit, e.falls, e.windows, e.mean_body_error_cm, e.seconds);
  };
  std::printf("held-out tracking, %zu windows of 5 s (test split, clean clips):\n",
              corpora->held_out.size());
  if (!args.model.empty()) {
    auto imitator = policy::PolicyImitator::load(args.model, skeleton);
    if (!imitator) return report(imitator.error());
    auto e = policy::evaluate_tracking(**imitator, corpora->held_out, skeleton, args.threads);
    if (!e) return report(e.error());
    print("policy", *e);
  }
  for (double hz : {240.0, 120.0}) {
    physics::HumanoidConfig config;
    config.timestep_s = 1.0 / hz;
    auto humanoid = physics::make_humanoid(skeleton, config);
    if (!humanoid) return report(humanoid.error());
    const physics::TrackingImitator tracker(*humanoid);
    auto e = policy::evaluate_tracking(tracker, corpora->held_out, skeleton, args.threads);
    if (!e) return report(e.error());
    print(hz == 240 ? "PD tracker, 240 Hz (scoring)" : "PD tracker, 120 Hz", *e);
  }
  return 0;
}

// The columns of curve.csv by header name; every row's values (empty cells: NaN).
Result<std::map<std::string, std::vector<double>>> read_curve(const std::string& path) {
  std::ifstream in(path);
  if (!in) return fail_file(path, "cannot open");
  std::string line;
  if (!std::getline(in, line)) return fail_file(path, "empty");
  auto split = [](const std::string& text) {
    std::vector<std::string> cells;
    std::stringstream ss(text);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (!text.empty() && text.back() == ',') cells.emplace_back();
    return cells;
  };
  const std::vector<std::string> names = split(line);
  std::map<std::string, std::vector<double>> columns;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != names.size())
      return fail_file(path, "row " + std::to_string(row) + " has " + std::to_string(cells.size()) +
                                 " cells, the header " + std::to_string(names.size()));
    for (size_t i = 0; i < names.size(); ++i) {
      char* end = nullptr;
      const double v = cells[i].empty() ? std::nan("") : std::strtod(cells[i].c_str(), &end);
      if (!cells[i].empty() && (end == cells[i].c_str() || *end != '\0'))
        return fail_file(path,
                         "row " + std::to_string(row) + ": '" + cells[i] + "' is not a number");
      columns[names[i]].push_back(v);
    }
  }
  if (!columns.count("iteration") || columns["iteration"].empty())
    return fail_file(path, "not a curve.csv of dancerl policy train (no iteration rows)");
  return columns;
}

struct PlotArgs {
  std::string curve;
  std::string out = "curve.png";
};

// The training curve: r_G per step, and the held-out evaluation's r_imit, falls and body
// error against the iteration (after it: iteration + 1).
int run_plot(const PlotArgs& args) {
  auto columns = read_curve(args.curve);
  if (!columns) return report(columns.error());
  const std::vector<std::pair<std::string, std::string>> panels_of = {
      {"mean_r_goal", "training r_G per step"},
      {"eval_r_imit", "held-out r_imit (eq. 5)"},
      {"eval_falls", "held-out falls"},
      {"eval_body_error_cm", "held-out body error (cm)"}};
  std::vector<metrics_store::PlotPanel> panels;
  const std::vector<double>& iteration = (*columns)["iteration"];
  for (const auto& [column, title] : panels_of) {
    if (!columns->count(column)) return report(Error{args.curve + ": no column '" + column + "'"});
    metrics_store::PlotSeries series{.label = "policy"};
    const std::vector<double>& values = (*columns)[column];
    for (size_t i = 0; i < iteration.size(); ++i)
      if (std::isfinite(values[i]))
        series.points.push_back({static_cast<int64_t>(iteration[i]) + 1, values[i], 1});
    panels.push_back({title, {series}});
  }
  auto image = metrics_store::draw_plot(panels, {.width = 960,
                                                 .height = 960,
                                                 .title = "imitation policy: " + args.curve,
                                                 .x_label = "iteration"});
  if (!image) return report(image.error());
  if (auto w = metrics_store::write_png(args.out, *image); !w) return report(w.error());
  std::printf("%s: %zu iterations plotted\n", args.out.c_str(), iteration.size());
  return 0;
}

}  // namespace

void add_policy_commands(CLI::App& app) {
  auto* policy_cmd = app.add_subcommand("policy", "The learned imitation policy (PPO with AMP)");
  policy_cmd->require_subcommand(1);

  auto train_args = std::make_shared<TrainArgs>();
  auto* train = policy_cmd->add_subcommand(
      "train", "Train the imitation policy in one process (resumable; Ctrl-C saves)");
  train->add_option("--corpus", train_args->corpus, "corpus folder")->capture_default_str();
  train->add_option("--out", train_args->out, "run folder: policy.state, policy.model, curve.csv")
      ->capture_default_str();
  train
      ->add_option("--iterations", train_args->iterations,
                   "train until this many iterations in all")
      ->check(cli::range(1, 10000000))
      ->capture_default_str();
  train->add_flag("--resume", train_args->resume,
                  "continue the run of --out from its policy.state");
  train
      ->add_option("--init", train_args->init,
                   "a new run that starts from this policy file's weights and normalizer (fresh "
                   "value function, discriminator and optimizer)")
      ->excludes("--resume");
  train->add_option("--rollouts", train_args->rollouts, "rollouts per iteration")
      ->check(cli::range(1, 4096))
      ->capture_default_str();
  train->add_option("--steps", train_args->steps, "environment steps per rollout")
      ->check(cli::range(1, 1000000))
      ->capture_default_str();
  train
      ->add_option("--episode-steps", train_args->episode_steps,
                   "an episode is cut after this many steps")
      ->check(cli::range(1, 1000000))
      ->capture_default_str();
  train->add_option("--threads", train_args->threads, "rollout threads")
      ->check(cli::range(1, kMaxThreads))
      ->capture_default_str();
  train->add_option("--seed", train_args->seed, "seed of a new run")->capture_default_str();
  train
      ->add_option("--checkpoint-every", train_args->checkpoint_every,
                   "save the state every N iterations")
      ->check(cli::range(0, 1000000))
      ->capture_default_str();
  train
      ->add_option("--eval-every", train_args->eval_every,
                   "held-out tracking evaluation every N (0: never)")
      ->check(cli::range(0, 1000000))
      ->capture_default_str();
  train->add_option("--eval-windows", train_args->eval_windows, "held-out 5 s windows evaluated")
      ->check(cli::range(1, 100000))
      ->capture_default_str();
  train
      ->add_option("--style-weight", train_args->style_weight,
                   "w_S of AMP's r = (1 - w_S) r_G + w_S r_S")
      ->check(cli::range(0.0, 1.0))
      ->capture_default_str();
  train->add_option("--lr", train_args->policy_lr, "the policy's Adam learning rate")
      ->check(cli::range(1e-8, 1e-1))
      ->capture_default_str();
  train->add_flag("--no-amp", train_args->no_amp,
                  "PPO on the imitation reward alone (no discriminator)");
  train->add_flag("--tiny", train_args->tiny,
                  "tiny networks and minibatches (tests; as policy-learner --tiny)");
  train
      ->add_option("--physics-hz", train_args->physics_hz,
                   "physics rate of a new run (default 120; --resume keeps the run's)")
      ->check(cli::range(50.0, 2000.0));
  train
      ->add_option("--residual-force-max", train_args->residual_force_max_bw,
                   "bound of the residual force on the pelvis of a new run, a fraction of body "
                   "weight (default 0.2; --resume keeps the run's)")
      ->check(cli::range(0.01, 1.0));
  train->add_flag(
      "--no-root-pd", train_args->no_root_pd,
      "the pelvis wrench is the policy's alone (default: residual on the tracker's root PD)");
  on_run(train, [train_args] { return run_train(*train_args); });

  auto eval_args = std::make_shared<EvalArgs>();
  auto* eval = policy_cmd->add_subcommand(
      "eval", "Held-out tracking of a policy file against the PD tracker (test split)");
  eval->add_option("--model", eval_args->model, "policy file (empty: the PD tracker alone)");
  eval->add_option("--corpus", eval_args->corpus, "corpus folder")->capture_default_str();
  eval->add_option("--windows", eval_args->windows, "held-out 5 s windows")
      ->check(cli::range(1, 100000))
      ->capture_default_str();
  eval->add_option("--threads", eval_args->threads, "threads")
      ->check(cli::range(1, kMaxThreads))
      ->capture_default_str();
  on_run(eval, [eval_args] { return run_eval(*eval_args); });

  auto plot_args = std::make_shared<PlotArgs>();
  auto* plot = policy_cmd->add_subcommand(
      "plot", "The training curve of a run as a PNG (from its curve.csv)");
  plot->add_option("CURVE", plot_args->curve, "a run's curve.csv (dancerl policy train)")
      ->required();
  plot->add_option("--out", plot_args->out, "the PNG")->capture_default_str();
  on_run(plot, [plot_args] { return run_plot(*plot_args); });
}

}  // namespace dancerl::cli
