// envs::Rng against CPython 3.11's `random` module.
//
// The MT vectors come from test/data/reference/mazebase_lightkey_traces.json
// (rng_test_vectors). The other expected values were printed by CPython
// 3.11.7 with the snippet quoted beside each test.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <numeric>
#include <span>
#include <stdexcept>
#include <vector>

#include "envs/random.h"
#include "support/reference_data.h"

namespace {

const nlohmann::json& mazebase_traces() {
  static const nlohmann::json doc =
      nlohmann::json::parse(msp_test::read_file(msp_test::reference_dir() / "mazebase_lightkey_traces.json"));
  return doc;
}

TEST(Rng, Uint32MatchesCPythonTestVectors) {
  const auto& vectors = mazebase_traces().at("rng_test_vectors").at("uint32");
  ASSERT_EQ(vectors.size(), 4u);
  for (const auto& v : vectors) {
    const auto seed = v.at("seed").get<std::uint64_t>();
    envs::Rng rng(seed);
    const auto& want = v.at("first_uint32");
    ASSERT_EQ(want.size(), 8u);
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(rng.next_u32(), want[i].get<std::uint32_t>()) << "seed " << seed << " output " << i;
    }
  }
}

TEST(Rng, RandomMatchesCPythonTestVectors) {
  envs::Rng rng(0);
  const auto& want = mazebase_traces().at("rng_test_vectors").at("random_seed0_first4");
  ASSERT_EQ(want.size(), 4u);
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(rng.random(), want[i].get<double>()) << "random() #" << i;  // bit-exact
  }
}

TEST(Rng, ReseedRestartsTheStream) {
  envs::Rng a(42);
  const std::uint32_t first = a.next_u32();
  a.next_u32();
  a.seed(42);
  EXPECT_EQ(a.next_u32(), first);
}

// Several refills of the 624-word state.
// r = random.Random(123); xs = [r.getrandbits(32) for _ in range(2000)]
// xs[623], xs[624], xs[1247], xs[1248], xs[1871], xs[1872], xs[1999], sum(xs)
TEST(Rng, ManyOutputsAcrossTwistsMatchCPython) {
  envs::Rng rng(123);
  std::vector<std::uint64_t> xs;
  std::uint64_t sum = 0;
  for (int i = 0; i < 2000; ++i) {
    xs.push_back(rng.getrandbits(32));
    sum += xs.back();
  }
  EXPECT_EQ(xs[623], 331007188u);
  EXPECT_EQ(xs[624], 4224834062u);
  EXPECT_EQ(xs[1247], 3301299072u);
  EXPECT_EQ(xs[1248], 3531223953u);
  EXPECT_EQ(xs[1871], 826648881u);
  EXPECT_EQ(xs[1872], 149942897u);
  EXPECT_EQ(xs[1999], 23531746u);
  EXPECT_EQ(sum, 4234952263977ULL);
}

// random.Random(2**40 + 5): [r.getrandbits(32) for _ in range(4)]
TEST(Rng, SeedWiderThan32BitsUsesTwoKeyWords) {
  envs::Rng rng((std::uint64_t{1} << 40) + 5);
  const std::array<std::uint32_t, 4> want = {2166296868u, 2220160828u, 1153647273u, 2850991874u};
  for (std::uint32_t w : want) EXPECT_EQ(rng.getrandbits(32), w);
}

// r = random.Random(0); r.getrandbits(40), r.getrandbits(64), r.getrandbits(1), r.getrandbits(33)
TEST(Rng, GetrandbitsWideMatchesCPython) {
  envs::Rng rng(0);
  EXPECT_EQ(rng.getrandbits(40), 424533559245ULL);
  EXPECT_EQ(rng.getrandbits(64), 16422101724900707500ULL);
  EXPECT_EQ(rng.getrandbits(1), 0ULL);
  EXPECT_EQ(rng.getrandbits(33), 173879092ULL);
  EXPECT_THROW(rng.getrandbits(0), std::invalid_argument);
  EXPECT_THROW(rng.getrandbits(65), std::invalid_argument);
}

// r = random.Random(5); [r.randint(-3, 3) for _ in range(10)], r.randint(0, 2**40)
TEST(Rng, RandintMatchesCPython) {
  envs::Rng rng(5);
  const std::array<int, 10> want = {1, -1, 2, -1, 3, 2, 3, 2, 2, 1};
  for (int w : want) EXPECT_EQ(rng.randint(-3, 3), w);
  EXPECT_EQ(rng.randint(0, std::int64_t{1} << 40), 549512532852LL);
  EXPECT_THROW(rng.randint(3, 2), std::invalid_argument);
}

// randbelow(1) still draws: getrandbits(1) until it yields 0 (docs/environments.md,
// "MazeBase: CPython's random numbers").
TEST(Rng, RandbelowOneConsumesOutputs) {
  envs::Rng a(0), b(0);
  EXPECT_EQ(a.randbelow(1), 0u);
  // seed 0's first outputs are 3626764237 (top bit 1), 1654615998 (top bit 0):
  // randbelow(1) rejects the first and accepts the second.
  b.next_u32();
  b.next_u32();
  EXPECT_EQ(a.next_u32(), b.next_u32());
  EXPECT_THROW(a.randbelow(0), std::invalid_argument);
}

// r = random.Random(12345); [r.choice(range(7)) for _ in range(8)]
TEST(Rng, ChoiceMatchesCPython) {
  envs::Rng rng(12345);
  std::vector<int> seq(7);
  std::iota(seq.begin(), seq.end(), 0);
  const std::array<int, 8> want = {3, 5, 0, 6, 6, 6, 2, 6};
  for (int w : want) EXPECT_EQ(rng.choice(seq), w);
  // choice returns a reference into the sequence.
  int& ref = rng.choice(seq);
  ref = 100;
  EXPECT_NE(std::find(seq.begin(), seq.end(), 100), seq.end());
  std::vector<int> empty;
  envs::Rng c(1), d(1);
  EXPECT_THROW(c.choice(empty), std::out_of_range);
  EXPECT_EQ(c.next_u32(), d.next_u32()) << "an empty choice must not consume randomness";
}

// r = random.Random(12345); x = list(range(10)); r.shuffle(x)
TEST(Rng, ShuffleMatchesCPython) {
  envs::Rng rng(12345);
  std::array<int, 10> x;
  std::iota(x.begin(), x.end(), 0);
  rng.shuffle(x);
  const std::array<int, 10> want = {8, 7, 3, 5, 1, 2, 9, 4, 0, 6};
  EXPECT_EQ(x, want);
}

// r = random.Random(2024); r.sample(range(30), 6)    (pool branch)
// r = random.Random(2024); r.sample(range(1000), 8)  (set branch)
// r = random.Random(3); r.sample(range(5), 5)
TEST(Rng, SampleMatchesCPythonInBothBranches) {
  {
    envs::Rng rng(2024);
    const std::vector<std::size_t> want = {15, 5, 23, 18, 9, 6};
    EXPECT_EQ(rng.sample_indices(30, 6), want);
  }
  {
    envs::Rng rng(2024);
    const std::vector<std::size_t> want = {481, 186, 745, 592, 311, 205, 908, 740};
    EXPECT_EQ(rng.sample_indices(1000, 8), want);
  }
  {
    envs::Rng rng(3);
    const std::vector<char> pop = {'a', 'b', 'c', 'd', 'e'};
    const std::vector<char> want = {'b', 'e', 'd', 'c', 'a'};
    EXPECT_EQ(rng.sample(std::span<const char>(pop), 5), want);
  }
  envs::Rng rng(0);
  EXPECT_TRUE(rng.sample_indices(5, 0).empty());
  EXPECT_THROW(rng.sample_indices(5, 6), std::invalid_argument);
}

// r = random.Random(7); [r.randrange(10), r.randrange(5,17), r.randrange(20,3,-4),
//                        r.randrange(0,100,7), r.randrange(-5,5)]
TEST(Rng, RandrangeMatchesCPython) {
  envs::Rng rng(7);
  EXPECT_EQ(rng.randrange(10), 5);
  EXPECT_EQ(rng.randrange(5, 17), 7);
  EXPECT_EQ(rng.randrange(20, 3, -4), 8);
  EXPECT_EQ(rng.randrange(0, 100, 7), 70);
  EXPECT_EQ(rng.randrange(-5, 5), -5);
  EXPECT_THROW(rng.randrange(0), std::invalid_argument);
  EXPECT_THROW(rng.randrange(5, 5), std::invalid_argument);
  EXPECT_THROW(rng.randrange(0, 10, 0), std::invalid_argument);
  EXPECT_THROW(rng.randrange(0, 10, -1), std::invalid_argument);
  EXPECT_THROW(rng.randrange(10, 0, 2), std::invalid_argument);
}

// r = random.Random(99); r.uniform(-2.5, 4.0), r.uniform(10, 1)
TEST(Rng, UniformMatchesCPython) {
  envs::Rng rng(99);
  EXPECT_EQ(rng.uniform(-2.5, 4.0), 0.12585748713383094);
  EXPECT_EQ(rng.uniform(10, 1), 8.199320998825492);
}

TEST(Rng, StateRoundTrip) {
  envs::Rng rng(11);
  for (int i = 0; i < 700; ++i) rng.next_u32();  // cross a twist
  const envs::Rng::State saved = rng.state();
  std::vector<std::uint32_t> first;
  for (int i = 0; i < 10; ++i) first.push_back(rng.next_u32());
  rng.set_state(saved);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(rng.next_u32(), first[static_cast<std::size_t>(i)]);
}

}  // namespace
