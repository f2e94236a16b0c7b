// `dancerl physics mjcf`: write the humanoid's MJCF (to open in MuJoCo's `simulate`), and
// `dancerl physics imitate`: replay a .motion on the humanoid and print the rewards.

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "core/common/binary_io.hpp"
#include "core/policy/policy_imitator.hpp"
#include "core/motion/motion_file.hpp"
#include "core/physics/humanoid.hpp"
#include "core/physics/tracking_imitator.hpp"
#include "core/physics/rewards.hpp"

namespace dancerl::cli {
namespace {

// Write to a temporary file, then rename: never a half-written file, and a failure names
// the reason (write_file_atomic).
Status write_text(const std::string& path, const std::string& text) {
  return write_file_atomic(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

struct ModelArgs {
  double height_m = 1.70;
  double physics_hz = 240;
};

void add_model_options(CLI::App* cmd, ModelArgs& args) {
  cmd->add_option("--height", args.height_m, "body height (m)")
      ->check(cli::range(0.5, 2.5))
      ->capture_default_str();
  cmd->add_option("--hz", args.physics_hz, "physics rate (steps per second)")
      ->check(cli::range(60.0, 2000.0))
      ->capture_default_str();
}

Result<std::shared_ptr<const physics::Humanoid>> build(const ModelArgs& args) {
  physics::HumanoidConfig config;
  config.timestep_s = 1.0 / args.physics_hz;
  return physics::make_humanoid(motion::make_skeleton(args.height_m), config);
}

}  // namespace

void add_physics_commands(CLI::App& app) {
  auto* physics_cmd = app.add_subcommand("physics", "The simulated humanoid and imitation");
  physics_cmd->require_subcommand(1);

  {
    auto* mjcf = physics_cmd->add_subcommand(
        "mjcf", "Write the humanoid's MJCF model (open it with MuJoCo's simulate)");
    struct Args {
      ModelArgs model;
      std::string out;
    };
    auto args = std::make_shared<Args>();
    mjcf->add_option("--out", args->out, "the .xml file to write")->required();
    add_model_options(mjcf, args->model);
    on_run(mjcf, [args] {
      // Compile it first: never write a model that MuJoCo would reject.
      const auto humanoid = build(args->model);
      if (!humanoid) return report(humanoid.error());
      if (auto s = write_text(args->out, (*humanoid)->mjcf()); !s) return report(s.error());
      const mjModel* m = (*humanoid)->model();
      std::printf("%s: %d bodies, %d hinges, %d motors, %.1f kg, timestep %.6g s\n",
                  args->out.c_str(), m->nbody - 1, m->njnt - 1, m->nu,
                  (*humanoid)->total_mass_kg(), m->opt.timestep);
      return 0;
    });
  }

  {
    auto* imitate = physics_cmd->add_subcommand(
        "imitate", "Replay a .motion on the humanoid; print rewards, failure and speed");
    struct Args {
      ModelArgs model;
      std::string motion, out, imitator;
      double force_max_bw = 0.2;
      bool json = false;
    };
    auto args = std::make_shared<Args>();
    imitate->add_option("MOTION", args->motion, "a .motion file (the reference)")
        ->required()
        ->check(readable_file());
    imitate->add_option("--out", args->out, "write the imitated motion to this .motion file");
    imitate->add_option("--imitator", args->imitator,
                        "a policy file (dancerl policy train) imitates instead of the PD tracker");
    imitate->add_option("--fmax", args->force_max_bw, "residual force bound (x body weight)")
        ->check(cli::range(0.0, 10.0))
        ->capture_default_str();
    imitate->add_flag("--json", args->json, "print one JSON object");
    add_model_options(imitate, args->model);
    on_run(imitate, [args] {
      const auto reference = motion::read_motion(args->motion);
      if (!reference) return report(reference.error());
      const auto humanoid = build(args->model);
      if (!humanoid) return report(humanoid.error());
      physics::ImitatorConfig config;
      config.residual_force_max_bw = args->force_max_bw;
      std::unique_ptr<const physics::Imitator> imitator;
      if (args->imitator.empty()) {
        imitator = std::make_unique<physics::TrackingImitator>(*humanoid, config);
      } else {
        auto learned = policy::PolicyImitator::load(args->imitator, (*humanoid)->skeleton());
        if (!learned) return report(learned.error());
        imitator = std::move(*learned);
      }
      const auto start = std::chrono::steady_clock::now();
      const auto imitation = imitator->imitate(*reference);
      const double wall_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (!imitation) return report(imitation.error());
      const auto& skeleton = (*humanoid)->skeleton();
      const auto imit = physics::imitation_reward(*reference, imitation->imitated, skeleton);
      const auto policy = physics::policy_reward(*reference, *imitation, skeleton);
      const auto anti = physics::anti_freezing_reward(*reference);
      if (!imit) return report(imit.error());
      if (!policy) return report(policy.error());
      if (!anti) return report(anti.error());
      if (!args->out.empty())
        if (auto s = motion::write_motion(args->out, imitation->imitated); !s)
          return report(s.error());
      const double speed = reference->duration_s() / wall_s;
      if (args->json) {
        std::printf(
            "{\"frames\": %d, \"r_imit\": %.6g, \"r_imit_terms\": [%.6g, %.6g, %.6g, %.6g], "
            "\"r_policy\": %.6g, \"r_anti\": %.6g, \"failed\": %s, \"first_failed_frame\": "
            "%d, \"failure\": \"%s\", \"residual_force_max_bw\": %.6g, "
            "\"residual_force_mean_bw\": %.6g, \"physics_steps\": %ld, \"wall_s\": %.6g, "
            "\"sim_s_per_wall_s\": %.6g}\n",
            reference->frames(), imit->total, imit->terms[0], imit->terms[1], imit->terms[2],
            imit->terms[3], policy->total, anti->total, imitation->failed ? "true" : "false",
            imitation->first_failed_frame, physics::failure_name(imitation->failure),
            imitation->max_residual_force_bw(), imitation->mean_residual_force_bw(),
            imitation->physics_steps, wall_s, speed);
        return 0;
      }
      std::printf("%s: %d frames, %.2f s\n", args->motion.c_str(), reference->frames(),
                  reference->duration_s());
      std::printf(
          "  r_imit     %.4f  (local rot %.4f, joint vel %.4f, position %.4f, "
          "global rot %.4f)\n",
          imit->total, imit->terms[0], imit->terms[1], imit->terms[2], imit->terms[3]);
      std::printf("  r_policy   %.4f  (eq. 1 with the residual-force term)\n", policy->total);
      std::printf("  r_anti     %.4g\n", anti->total);
      std::printf("  residual   max %.3f, mean %.3f x body weight\n",
                  imitation->max_residual_force_bw(), imitation->mean_residual_force_bw());
      if (imitation->failed)
        std::printf("  failed     from frame %d (%s)\n", imitation->first_failed_frame,
                    physics::failure_name(imitation->failure));
      else
        std::printf("  failed     no\n");
      std::printf("  speed      %ld physics steps in %.3f s: %.1f simulated s per wall s\n",
                  imitation->physics_steps, wall_s, speed);
      return 0;
    });
  }
}

}  // namespace dancerl::cli
