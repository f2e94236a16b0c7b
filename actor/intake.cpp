#include "actor/intake.hpp"

#include <cstdio>

namespace dancerl::actor {

void Intake::log_once(const std::string& kind, const std::string& message) {
  if (logged_.insert(kind).second) std::fprintf(stderr, "dancerl actor: %s\n", message.c_str());
}

void Intake::on_catalog(msg::Catalog& c) {
  if (!o_.run.empty() && c.run_id() != o_.run) return;
  if (auto ok = wire::check_catalog(c); !ok) return log_once("catalog", ok.error().message);
  catalog = std::move(c);
}

bool Intake::on_weights(const msg::Weights& w) {
  if (!o_.run.empty() && w.run_id() != o_.run) return false;
  // One learner per run: the first whose weights arrive. Another publishing under the
  // same run id (a second learner started by mistake) is refused, never mixed in.
  const uint64_t learner = learners.try_emplace(w.run_id(), w.learner_id()).first->second;
  if (w.learner_id() != learner) {
    ++report_.conflicts;
    if (logged_.insert("conflict " + std::to_string(w.learner_id())).second)
      std::fprintf(stderr,
                   "dancerl actor: CONFLICT: weights of a second learner (id %016llx) under "
                   "run '%s', whose "
                   "learner is %016llx: refused\n",
                   static_cast<unsigned long long>(w.learner_id()), w.run_id().c_str(),
                   static_cast<unsigned long long>(learner));
    return false;
  }
  if (current && current->run_id == w.run_id() && w.version() == current->version) {
    // The same version again: a learner restarted with --resume (a new writer; the
    // same writer rediscovered after a network cut does not resend what this reader
    // already had). What this actor sent the dead learner is lost, so its tasks are
    // open again (the new learner drops what it already has as duplicates).
    current->mine.clear();
    current->done.clear();
    log_once("again", "weights v" + std::to_string(w.version()) +
                          " again (the learner restarted): its open tasks are redone");
    return false;
  }
  // An older version means the learner resumed from an older checkpoint: it is the
  // version the learner collects now, so it is taken like a new one.
  if (current && current->run_id == w.run_id() && w.version() < current->version)
    log_once("back", "weights v" + std::to_string(w.version()) + " after v" +
                         std::to_string(current->version) +
                         ": the learner resumed from an older checkpoint");
  auto model = wire::read_weights(w);
  if (!model) {
    ++report_.refused_weights;
    log_once("weights", model.error().message);
    return false;
  }
  const bool same_config = current && current->model.config == model->config;
  Current next;
  next.run_id = w.run_id();
  next.version = w.version();
  next.tasks = w.tasks();
  if (same_config)
    next.denoiser = std::move(current->denoiser);
  else
    next.denoiser = std::make_unique<diffusion::Denoiser<float>>(model->config);
  next.model = std::move(*model);
  current = std::move(next);
  last_weights = Clock::now();
  if (o_.verbose)
    std::fprintf(stderr, "dancerl actor %s: weights v%u of run %s (%zu tasks)\n", actor_id_.c_str(),
                 current->version, current->run_id.c_str(), current->tasks.size());
  return true;
}

void Intake::on_progress(const msg::Progress& p) {
  if (current && p.run_id() == current->run_id && p.version() == current->version)
    current->done.insert(p.done().begin(), p.done().end());
}

void Intake::on_status(const msg::Status& st) {
  peers.on_status(st);
}

}  // namespace dancerl::actor
