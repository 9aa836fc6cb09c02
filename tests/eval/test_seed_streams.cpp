// The evaluation's world seeds come from separate streams: no world is both trained on and
// measured on, and the held-out suite shares a world with nothing else.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>

#include "granular/common/errors.hpp"
#include "granular/eval/seed_streams.hpp"
#include "granular/eval/suite.hpp"

using namespace granular::eval;

TEST(SeedStreams, NoWorldSeedRepeatsAcrossTrainingTuningAndEverySuite) {
  // Which use each seed belongs to; a second use of a seed fails.
  std::map<std::uint64_t, std::string> used;
  auto use = [&](std::uint64_t seed, const std::string& who) {
    const auto [it, fresh] = used.emplace(seed, who);
    EXPECT_TRUE(fresh) << "world seed " << seed << " of " << who << " is also one of "
                       << it->second;
  };
  // Training cycles as the bench and `granular train` run them (train seeds 1-3, far more
  // cycles than any run uses), and each replicate of every suite the bench offers.
  for (std::uint64_t train_seed = 1; train_seed <= 3; ++train_seed)
    for (std::uint64_t i = 0; i < 2000; ++i)
      use(world_seed(SeedStream::training, train_seed, i), "training");
  for (int k = 0; k < 3; ++k) {
    const std::uint64_t shift = static_cast<std::uint64_t>(k) * kReplicateStride;
    for (const auto& r : paper_suite()) use(r.seed + shift, "paper");
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      for (const auto& r : random_suite(500, seed)) use(r.seed + shift, "random");
      for (const auto& r : tuning_suite(200, seed)) use(r.seed + shift, "tuning");
      for (const auto& r : thin_suite(200, seed)) use(r.seed + shift, "thin");
      for (const auto& r : small_suite(200, seed)) use(r.seed + shift, "small");
      if (seed == 1)
        for (const auto& r : transfer_suite(200)) use(r.seed + shift, "transfer");
    }
    for (const auto& r : load_suite("heldout:1000")) use(r.seed + shift, "heldout");
  }
  EXPECT_EQ(used.size(), 3u * 2000u + 3u * (10u + 3u * 1100u + 200u + 1000u));
}

TEST(SeedStreams, EachStreamDrawsItsOwnRequests) {
  // Same size, same stream seed: different targets (a held-out suite is not the random one
  // under other seeds).
  const auto random = random_suite(20, 1);
  const auto heldout = heldout_suite(20);
  const auto tuning = tuning_suite(20, 1);
  int same = 0;
  for (std::size_t i = 0; i < 20; ++i)
    same +=
        random[i].target_mg == heldout[i].target_mg || tuning[i].target_mg == heldout[i].target_mg;
  EXPECT_LT(same, 3);
  EXPECT_EQ(load_suite("heldout:20").size(), 20u);
  EXPECT_EQ(load_suite("tuning:5:2")[0].seed, world_seed(SeedStream::tuning, 2, 1));
  EXPECT_EQ(load_suite("thin:5:2")[0].seed, world_seed(SeedStream::thin, 2, 1));
  EXPECT_EQ(load_suite("small:5:2")[0].seed, world_seed(SeedStream::small, 2, 1));
  EXPECT_EQ(load_suite("small:5")[0].seed, world_seed(SeedStream::small, 1, 1));
}

TEST(SeedStreams, TheSmallSuiteDrawsFiveToTwentyMilligramTargets) {
  const auto small = load_suite("small:200");
  ASSERT_EQ(small.size(), 200u);
  double min_target = 1e9, max_target = 0;
  int regular = 0;
  for (const auto& r : small) {
    min_target = std::min(min_target, r.target_mg);
    max_target = std::max(max_target, r.target_mg);
    EXPECT_GE(r.container_mg, 1000.0);
    EXPECT_LE(r.container_mg, 3500.0);
    regular += r.container_mg >= 3000.0;
  }
  EXPECT_GE(min_target, 5.0);
  EXPECT_LE(max_target, 20.0);
  EXPECT_GT(max_target - min_target, 12.0);  // spread over the range, not one value
  EXPECT_EQ(regular, 40);                    // one in five a regular case
  // Reproducible, its own draw: not the random suite's targets scaled.
  EXPECT_EQ(load_suite("small:200")[17].target_mg, small[17].target_mg);
  EXPECT_NE(load_suite("small:200:2")[17].target_mg, small[17].target_mg);
  EXPECT_NE(small_suite(20, 1)[3].container_mg, random_suite(20, 1)[3].container_mg);
  EXPECT_THROW((void)load_suite("small:0"), granular::UsageError);
  EXPECT_THROW((void)load_suite("small:x"), granular::UsageError);
  EXPECT_THROW((void)load_suite("small:5:-1"), granular::UsageError);
  EXPECT_THROW((void)load_suite("small:5:2000000"), granular::UsageError);
}

TEST(SeedStreams, TheThinSuiteDrawsThinSourcesOnly) {
  const auto thin = load_suite("thin:200");
  ASSERT_EQ(thin.size(), 200u);
  double min_source = 1e9, max_source = 0, min_target = 1e9, max_target = 0;
  for (const auto& r : thin) {
    min_source = std::min(min_source, r.container_mg);
    max_source = std::max(max_source, r.container_mg);
    min_target = std::min(min_target, r.target_mg);
    max_target = std::max(max_target, r.target_mg);
  }
  EXPECT_GE(min_source, 1000.0);
  EXPECT_LE(max_source, 1400.0);
  EXPECT_GE(min_target, 100.0);
  EXPECT_LE(max_target, 200.0);
  EXPECT_GT(max_source - min_source, 300.0);  // spread over the range, not one value
  EXPECT_GT(max_target - min_target, 80.0);
  EXPECT_THROW((void)load_suite("thin:0"), granular::UsageError);
}

TEST(SeedStreams, RefusesSeedsAndIndicesOutsideTheirFields) {
  EXPECT_THROW((void)world_seed(SeedStream::random, kMaxStreamSeed + 1, 0), granular::UsageError);
  EXPECT_THROW((void)world_seed(SeedStream::random, 1, kMaxStreamIndex + 1), granular::UsageError);
  EXPECT_THROW((void)load_suite("random:5:2000000"), granular::UsageError);
  EXPECT_THROW((void)load_suite("heldout:5:2"), granular::UsageError);
  EXPECT_THROW((void)load_suite("heldout:x"), granular::UsageError);
}
