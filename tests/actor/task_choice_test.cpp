#include "actor/task_choice.hpp"

#include <gtest/gtest.h>

#include <set>
#include <vector>

namespace dancerl::actor {
namespace {

std::optional<size_t> choose(const std::vector<uint32_t>& open, const std::vector<Claim>& claims,
                             double own_task_s) {
  return choose_task(open, claims, own_task_s, 0);
}

std::set<uint32_t> reachable(const std::vector<uint32_t>& open, const std::vector<Claim>& claims,
                             double own_task_s) {
  std::set<uint32_t> tasks;
  for (uint64_t r = 0; r < 64; ++r)
    if (auto i = choose_task(open, claims, own_task_s, r)) tasks.insert(open[*i]);
  return tasks;
}

TEST(TaskChoice, TakesAnyOpenTaskWhenNobodyHoldsOne) {
  EXPECT_EQ(reachable({4, 7, 9}, {}, 1.5), (std::set<uint32_t>{4, 7, 9}));
  EXPECT_FALSE(choose_task({}, {}, 1.5, 3).has_value());
}

TEST(TaskChoice, LeavesTasksOtherActorsWorkOn) {
  const std::vector<Claim> claims = {{7, 0.5, 1.5}, {9, 0.2, 1.5}};
  EXPECT_EQ(reachable({4, 7, 9}, claims, 1.5), (std::set<uint32_t>{4}));
}

TEST(TaskChoice, WaitsWhenTheHoldersAreExpectedToFinishFirst) {
  // Same speed, started 0.5 s ago: the holder is 1 s from done, this actor 1.5 s.
  EXPECT_FALSE(choose({7}, {{7, 0.5, 1.5}}, 1.5).has_value());
}

TEST(TaskChoice, LeavesAHolderOfTheSameSpeedAlone) {
  // Just started, a hair slower: taking it would save nothing worth a sample.
  EXPECT_FALSE(choose({7}, {{7, 0.01, 1.71}}, 1.66).has_value());
}

TEST(TaskChoice, TakesTheTaskOfASlowHolder) {
  // The holder takes 6 s a task and has had it 1 s; this actor needs 1.5 s.
  EXPECT_EQ(choose({7}, {{7, 1.0, 6.0}}, 1.5), std::optional<size_t>(0));
  // ... but not while a task nobody holds is open.
  EXPECT_EQ(reachable({3, 7}, {{7, 1.0, 6.0}}, 1.5), (std::set<uint32_t>{3}));
}

TEST(TaskChoice, TakesTheTaskOfAHolderPresumedDead) {
  // Twice its own mean without a new announcement: this actor is slower, still it takes it.
  EXPECT_FALSE(choose({7}, {{7, 2.9, 1.5}}, 4.0).has_value());
  EXPECT_EQ(choose({7}, {{7, 3.1, 1.5}}, 4.0), std::optional<size_t>(0));
}

TEST(TaskChoice, AHolderOfUnknownSpeedIsJudgedByThisActorsOwn) {
  EXPECT_FALSE(choose({7}, {{7, 2.9, 0}}, 1.5).has_value());
  EXPECT_EQ(choose({7}, {{7, 3.1, 0}}, 1.5), std::optional<size_t>(0));
  // Nobody's speed is known yet (the first tasks of a run).
  EXPECT_FALSE(choose({7}, {{7, kUnknownHolderDeadAfterS - 1, 0}}, 0).has_value());
  EXPECT_EQ(choose({7}, {{7, kUnknownHolderDeadAfterS + 1, 0}}, 0), std::optional<size_t>(0));
}

TEST(TaskChoice, ATaskHeldByTwoIsTakenOnlyIfBothAreWorthIt) {
  const std::vector<Claim> one_dead = {{7, 10.0, 1.5}, {7, 0.1, 1.5}};
  EXPECT_FALSE(choose({7}, one_dead, 1.5).has_value());
  const std::vector<Claim> both_dead = {{7, 10.0, 1.5}, {7, 9.0, 1.5}};
  EXPECT_EQ(choose({7}, both_dead, 1.5), std::optional<size_t>(0));
}

TEST(TaskChoice, ActorsStartOnTheirOwnStripes) {
  // Two actors that got the weights at the same instant, neither claim heard yet: whatever
  // their random draws, they take different tasks.
  const std::vector<uint32_t> open = {0, 1, 2, 3, 4, 5};
  for (uint64_t r1 = 0; r1 < 16; ++r1)
    for (uint64_t r2 = 0; r2 < 16; ++r2) {
      const auto first = choose_task(open, {}, 1.5, r1, {0, 2});
      const auto second = choose_task(open, {}, 1.5, r2, {1, 2});
      ASSERT_TRUE(first && second);
      EXPECT_EQ(open[*first] % 2, 0u);
      EXPECT_EQ(open[*second] % 2, 1u);
    }
  // Its stripe done (or held), an actor takes what is free of the others'.
  std::set<uint32_t> tasks;
  for (uint64_t r = 0; r < 64; ++r)
    if (auto i = choose_task(std::vector<uint32_t>{3, 5, 6}, std::vector<Claim>{{6, 0.1, 1.5}}, 1.5,
                             r, {0, 2}))
      tasks.insert(std::vector<uint32_t>{3, 5, 6}[*i]);
  EXPECT_EQ(tasks, (std::set<uint32_t>{3, 5}));
  // One actor alone ({0, 1}) prefers nothing.
  EXPECT_EQ(reachable({4, 7, 9}, {}, 1.5), (std::set<uint32_t>{4, 7, 9}));
}

}  // namespace
}  // namespace dancerl::actor
