#include "learner/style_prior.hpp"

#include "core/common/number.hpp"
#include "core/physics/amp_features.hpp"
#include "core/policy/trainer.hpp"
#include "idl/wire/wire.hpp"
#include "storage/corpus/references.hpp"

namespace dancerl::learner {

nn::Index style_feature_size() {
  return physics::kAmpFeatureSize;
}

Status check_style_weight(double weight, const std::string& prior_file) {
  if (!(weight >= 0 && weight <= kMaxStyleWeight))
    return fail("the style weight (--style-weight) must be within [0, " +
                shortest_number(kMaxStyleWeight) + "], got " + shortest_number(weight));
  if (!prior_file.empty() && weight == 0)
    return fail("--style-prior starts the dance prior of a --style-weight above 0");
  return {};
}

Status check_style_prior_file(const std::string& path) {
  auto prior = control::load_dance_prior(path, style_feature_size());
  if (!prior) return std::unexpected(prior.error());
  return {};
}

Result<StylePrior> StylePrior::open(const std::string& corpus_dir,
                                    const std::vector<std::byte>& saved,
                                    const std::string& state_path, const std::string& prior_file,
                                    uint64_t seed, const control::DancePriorConfig& config) {
  auto corpus = corpus::load_corpus(corpus_dir);
  if (!corpus) return std::unexpected(corpus.error());
  auto references = corpus::load_references(*corpus, corpus::Split::kTrain, true);
  if (!references) return std::unexpected(references.error());
  auto real = policy::reference_transitions(*references);
  if (!real) return std::unexpected(real.error());
  StylePrior s;
  s.config_ = config;
  s.real_ = std::move(*real);
  Result<control::DancePrior> prior =
      !saved.empty()        ? control::dance_prior_from_bytes(saved, state_path + " (dance prior)",
                                                              style_feature_size())
      : !prior_file.empty() ? control::load_dance_prior(prior_file, style_feature_size())
                            : control::new_dance_prior(config, style_feature_size(), s.real_, seed);
  if (!prior) return std::unexpected(prior.error());
  s.prior_ = std::move(*prior);
  return s;
}

Result<StyleStep> StylePrior::step(const std::vector<Matrix<float>>& motions,
                                   nn::ThreadPool* pool) {
  // The samples' transitions back to back, (frames - 1) rows each.
  policy::ReferenceSet fakes;
  std::vector<nn::Index> rows;
  for (size_t i = 0; i < motions.size(); ++i) {
    fakes.ids.push_back("sample " + std::to_string(i));
    fakes.clips.push_back(wire::motion_from_rows(motions[i]));
    rows.push_back(std::max<nn::Index>(0, motions[i].rows() - 1));
  }
  auto fake = policy::reference_transitions(fakes);
  if (!fake) return fail("dance prior: " + fake.error().message);
  if (fake->rows() == 0) return fail("dance prior: no sample transitions");
  StyleStep step;
  if (prior_.steps == 0) {
    step.warmup_steps = config_.warmup_steps;
    (void)control::train_dance_prior(config_, prior_, real_, *fake, config_.warmup_steps, pool);
  }
  step.rewards = control::dance_style_rewards(prior_, *fake, rows);
  step.train = control::train_dance_prior(config_, prior_, real_, *fake, config_.steps, pool);
  return step;
}

}  // namespace dancerl::learner
