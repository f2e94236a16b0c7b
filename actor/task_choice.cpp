#include "actor/task_choice.hpp"

#include <vector>

namespace dancerl::actor {

namespace {

// True when this actor should take a task `claim` holds.
bool worth_taking(const Claim& claim, double own_task_s) {
  const double expected_s = claim.task_s > 0 ? claim.task_s : own_task_s;
  if (expected_s <= 0) return claim.age_s > kUnknownHolderDeadAfterS;
  if (claim.age_s > 2 * expected_s) return true;  // the holder is presumed dead
  // The holder is slow: it is expected to need more than twice what this actor would,
  // starting now. (Without the factor two, actors of the same speed took each other's last
  // tasks on the noise of their means.)
  return own_task_s > 0 && 2 * own_task_s < expected_s - claim.age_s;
}

}  // namespace

std::optional<size_t> choose_task(std::span<const uint32_t> open, std::span<const Claim> claims,
                                  double own_task_s, uint64_t random, Stripe stripe) {
  std::vector<size_t> mine, free, worth;  // free: held by nobody; mine: those of the stripe
  for (size_t i = 0; i < open.size(); ++i) {
    bool held = false, take = true;
    for (const Claim& c : claims)
      if (c.task == open[i]) {
        held = true;
        take = take && worth_taking(c, own_task_s);  // held by several: all must be worth it
      }
    if (!held) {
      free.push_back(i);
      if (stripe.count > 0 && open[i] % stripe.count == stripe.rank) mine.push_back(i);
    } else if (take) {
      worth.push_back(i);
    }
  }
  const std::vector<size_t>& pool = !mine.empty() ? mine : !free.empty() ? free : worth;
  if (pool.empty()) return std::nullopt;
  return pool[random % pool.size()];
}

}  // namespace dancerl::actor
