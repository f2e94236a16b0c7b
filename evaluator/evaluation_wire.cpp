#include "evaluator/evaluation_wire.hpp"

#include <utility>

namespace dancerl::evaluator {

std::vector<EvaluationTrack> evaluation_tracks(const msg::Catalog& catalog) {
  std::vector<EvaluationTrack> tracks;
  tracks.reserve(catalog.tracks().size());
  for (const msg::Track& t : catalog.tracks())
    tracks.push_back({.id = t.id(),
                      .split = t.split(),
                      .features = wire::track_features(t),
                      .beat_times_s = t.beat_times_s()});
  return tracks;
}

diffusion::Checkpoint evaluation_checkpoint(wire::WireModel&& model) {
  diffusion::Checkpoint checkpoint;
  checkpoint.config = model.config;
  checkpoint.normalizer = std::move(model.motion_normalizer);
  checkpoint.music_normalizer = std::move(model.music_normalizer);
  checkpoint.state.params = std::move(model.params);
  return checkpoint;
}

metrics_store::EvaluationRecord evaluation_record(Evaluation&& evaluation,
                                                  const std::string& run_id, uint32_t version,
                                                  double finished_unix_s) {
  metrics_store::EvaluationRecord record;
  record.run_id = run_id;
  record.version = version;
  record.samples = evaluation.samples;
  record.metrics = std::move(evaluation.metrics);
  record.finished_unix_s = finished_unix_s;
  return record;
}

}  // namespace dancerl::evaluator
