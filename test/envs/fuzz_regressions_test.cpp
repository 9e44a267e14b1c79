// Inputs the fuzzers of test/fuzz/ found, replayed in the normal suite: each
// must give a result or the loader's documented error, nothing else.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "envs/env.h"
#include "envs/mazebase_lightkey.h"
#include "envs/traces.h"
#include "envs_test_util.h"

namespace {

namespace fs = std::filesystem;
using envs_test::TempFile;

std::vector<fs::path> regressions(const std::string& target) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(fs::path(MSP_SOURCE_DIR) / "test" / "fuzz" / "regressions" / target)) {
    out.push_back(e.path());
  }
  return out;
}

// envs::replay_trace_file's contract: a report or envs::Error.
void expect_replay_contract(const fs::path& p) {
  try {
    (void)envs::replay_trace_file(p).ok();
  } catch (const envs::Error&) {
  } catch (const std::exception& e) {
    ADD_FAILURE() << p << ": an exception outside envs::Error escaped: " << e.what();
  }
}

TEST(FuzzRegressions, TraceFiles) {
  const auto files = regressions("fuzz_trace");
  ASSERT_FALSE(files.empty());
  for (const auto& f : files) expect_replay_contract(f);
}

TEST(FuzzRegressions, NumberOverflowIsAParseErrorNamingTheFile) {
  // Found by fuzz_trace: nlohmann's out_of_range.406 escaped the reader,
  // which only caught parse_error.
  const TempFile f(R"({"header":{},"acrobot":{"episodes":[{"id":1e999}]}})");
  try {
    envs::replay_trace_file(f.path());
    ADD_FAILURE() << "no error";
  } catch (const envs::ParseError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(f.path().string()), std::string::npos) << m;
    EXPECT_NE(m.find("not valid JSON"), std::string::npos) << m;
    EXPECT_NE(m.find("number overflow"), std::string::npos) << m;
  }
}

}  // namespace
