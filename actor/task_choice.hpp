#pragma once
// Which task of the current version an actor takes next. Every actor announces the task it is
// working on and the one it published last in its heartbeat (dancerl/status, counters "task"
// and "sent"; peers.hpp), so the others leave them alone:
// without that, actors picking at random among the open tasks took the same one about
// ln(open tasks) times per iteration and per pair of actors (measured: 4-7 extra samples per
// 128 tasks with two actors), and each such copy is a whole sample thrown away. A task another
// actor holds is still taken when that is worth it, so a slow or dead actor never holds an
// iteration up: when the holder is expected to need more than twice as long as this actor would,
// starting now (a slow holder), or when it has had the task for more than twice what a task takes
// it (it is presumed dead). Among the tasks nobody holds, an actor prefers those of its stripe
// (task id modulo the number of actors it hears equal to its rank among them): actors that get
// new weights at the same instant, before they hear each other's claims, then start on
// different tasks (drawn at random alone, two actors start on the same task once in every
// (open tasks) iterations).

#include <cstdint>
#include <optional>
#include <span>

namespace dancerl::actor {

// Another actor's announced task.
struct Claim {
  uint32_t task = 0;
  double age_s = 0;   // since this actor first heard the claim
  double task_s = 0;  // the claimer's mean seconds per task (its heartbeat's counters); 0: unknown
};

// This actor's rank among `count` actors (peers.hpp); {0, 1}: no preference.
struct Stripe {
  size_t rank = 0;
  size_t count = 1;
  bool operator==(const Stripe&) const = default;
};

// A holder whose speed nobody knows yet is presumed dead after this long.
inline constexpr double kUnknownHolderDeadAfterS = 10.0;

// Index into `open` (tasks nobody has finished and this actor has not done) of the task to
// take: one at random (`random`) among those no other actor holds (those of `stripe` first),
// else among the held ones worth taking (above); nullopt: every open task is held by another actor
// that is expected to finish it sooner (wait and ask again). `own_task_s`: this actor's mean
// seconds per task, 0 if it has done none.
std::optional<size_t> choose_task(std::span<const uint32_t> open, std::span<const Claim> claims,
                                  double own_task_s, uint64_t random, Stripe stripe = {});

}  // namespace dancerl::actor
