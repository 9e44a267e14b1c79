// Trace replay: the golden classic-control file, layout detection, and every
// kind of bad input (a changed number, a dropped or mistyped field, a
// truncated or missing file) giving a mismatch or a ParseError.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "envs/env.h"
#include "envs/traces.h"
#include "envs_test_util.h"
#include "support/reference_data.h"

namespace {

using envs_test::contains;
using envs_test::TempFile;
using nlohmann::json;

std::filesystem::path trace_path() { return msp_test::reference_dir() / "classic_control_traces.json"; }

const std::string& trace_text() {
  static const std::string text = msp_test::read_file(trace_path());
  return text;
}

const json& trace_doc() {
  static const json doc = json::parse(trace_text());
  return doc;
}

std::string parse_error_of(const json& doc) {
  try {
    envs::replay_classic_control(doc);
  } catch (const envs::ParseError& e) {
    return e.what();
  }
  return "";
}

TEST(Traces, GoldenClassicControlFileReplaysWithinTolerances) {
  const envs::ReplayReport report = envs::replay_trace_file(trace_path());
  EXPECT_EQ(report.layout, "classic-control");
  for (const std::string& m : report.mismatches) ADD_FAILURE() << m;
  ASSERT_TRUE(report.ok());
  ASSERT_EQ(report.envs.size(), 3u);
  const struct {
    const char* env;
    int episodes;
    long long steps;
  } expected[] = {{"acrobot", 30, 8526}, {"cartpole", 10, 1123}, {"mountaincar", 10, 3765}};
  for (std::size_t i = 0; i < 3; ++i) {
    const envs::ReplayEnvResult& r = report.envs[i];
    EXPECT_EQ(r.env, expected[i].env);
    EXPECT_EQ(r.episodes, expected[i].episodes);
    EXPECT_EQ(r.steps, expected[i].steps);
    EXPECT_EQ(r.mismatches, 0);
    std::cout << "[ replay   ] " << r.env << ": worst deviation " << r.worst_deviation << "\n";
  }
}

TEST(Traces, DetectsBothLayouts) {
  EXPECT_EQ(envs::detect_trace_layout(trace_doc()), "classic-control");
  const json mazebase = {{"meta", json::object()}, {"vocabulary", json::array()}, {"episodes", json::array()}};
  EXPECT_EQ(envs::detect_trace_layout(mazebase), "mazebase-lightkey");
  EXPECT_THROW(envs::detect_trace_layout(json::object()), envs::ParseError);
  EXPECT_THROW(envs::detect_trace_layout(json::array()), envs::ParseError);
  EXPECT_THROW(envs::detect_trace_layout(json{{"header", 1}}), envs::ParseError);
  json both = mazebase;
  both["header"] = json::object();
  both["acrobot"] = json::object();
  EXPECT_THROW(envs::detect_trace_layout(both), envs::ParseError);
}

TEST(Traces, AChangedStateNumberIsAMismatchNamingEpisodeAndStep) {
  json doc = json::object();
  doc["acrobot"] = trace_doc()["acrobot"];
  json& ep = doc["acrobot"]["episodes"][3];
  const int id = ep["id"].get<int>();
  ep["states"][10][2] = ep["states"][10][2].get<double>() + 1e-6;
  const envs::ReplayReport report = envs::replay_classic_control(doc);
  ASSERT_FALSE(report.ok());
  EXPECT_GE(report.envs.at(0).mismatches, 1);
  EXPECT_GE(report.envs.at(0).worst_deviation, 1e-6 * 0.99);
  const std::string& first = report.mismatches.front();
  EXPECT_TRUE(contains(first, "acrobot episode " + std::to_string(id) + " step 10")) << first;
  EXPECT_TRUE(contains(first, "state[2]")) << first;
}

TEST(Traces, ATinyChangeBelowTheRolloutToleranceIsStillCaughtByTheOneStepCheck) {
  json doc = json::object();
  doc["mountaincar"] = trace_doc()["mountaincar"];
  json& ep = doc["mountaincar"]["episodes"][0];
  ep["obs"][5][0] = ep["obs"][5][0].get<double>() + 1e-11;  // > 1e-12, < 1e-9
  const envs::ReplayReport report = envs::replay_classic_control(doc);
  ASSERT_EQ(report.mismatches.size(), 1u);
  EXPECT_TRUE(contains(report.mismatches[0], "step 5 (one-step check)")) << report.mismatches[0];
}

TEST(Traces, AChangedRewardOrTerminalIsAMismatch) {
  json doc = json::object();
  doc["cartpole"] = trace_doc()["cartpole"];
  doc["cartpole"]["episodes"][1]["rewards"][2] = 0.5;
  envs::ReplayReport report = envs::replay_classic_control(doc);
  ASSERT_FALSE(report.ok());
  EXPECT_TRUE(contains(report.mismatches.front(), "reward")) << report.mismatches.front();

  doc["cartpole"] = trace_doc()["cartpole"];
  // Episode 0 ends by a terminal step; claim it did not.
  json& ep = doc["cartpole"]["episodes"][0];
  ASSERT_EQ(ep["ended_by"], "terminal");
  const int last = ep["n_steps"].get<int>() - 1;
  ep["terminals"][last] = false;
  ep["ended_by"] = "step_cap_500";
  report = envs::replay_classic_control(doc);
  ASSERT_FALSE(report.ok());
  EXPECT_TRUE(contains(report.mismatches.front(), "terminal = true, expected false")) << report.mismatches.front();
}

TEST(Traces, AShortenedEpisodeIsALengthMismatch) {
  // Drop the terminal last step of a terminal episode and keep the file
  // consistent otherwise: our episode then ends one step later than claimed.
  json doc = json::object();
  doc["acrobot"] = trace_doc()["acrobot"];
  json* target = nullptr;
  for (json& ep : doc["acrobot"]["episodes"]) {
    if (ep["ended_by"] == "terminal" && ep["n_steps"].get<int>() > 2) {
      target = &ep;
      break;
    }
  }
  ASSERT_NE(target, nullptr);
  json& ep = *target;
  const int n = ep["n_steps"].get<int>();
  for (const char* key : {"actions", "states", "obs", "rewards", "terminals"}) ep[key].erase(n - 1);
  ep["n_steps"] = n - 1;
  // Pretend the new last step was the terminal one.
  ep["terminals"][n - 2] = true;
  ep["rewards"][n - 2] = 0.0;
  const envs::ReplayReport report = envs::replay_classic_control(doc);
  ASSERT_FALSE(report.ok());
  EXPECT_TRUE(contains(report.mismatches.front(), "step " + std::to_string(n - 2))) << report.mismatches.front();
}

TEST(Traces, MissingOrMistypedFieldsAreParseErrorsNamingTheField) {
  json doc = json::object();
  doc["acrobot"] = trace_doc()["acrobot"];
  json broken = doc;
  broken["acrobot"]["episodes"][2].erase("actions");
  std::string msg = parse_error_of(broken);
  EXPECT_TRUE(contains(msg, "acrobot.episodes[2]") && contains(msg, "'actions'")) << msg;

  broken = doc;
  broken["acrobot"]["episodes"][0]["actions"][4] = "left";
  msg = parse_error_of(broken);
  EXPECT_TRUE(contains(msg, "actions[4]") && contains(msg, "integer")) << msg;

  broken = doc;
  broken["acrobot"]["episodes"][0]["actions"][4] = 3;
  msg = parse_error_of(broken);
  EXPECT_TRUE(contains(msg, "not a valid action")) << msg;

  broken = doc;
  broken["acrobot"]["episodes"][0]["states"][1] = json::array({1.0, 2.0});
  msg = parse_error_of(broken);
  EXPECT_TRUE(contains(msg, "states[1]") && contains(msg, "expected 4 numbers")) << msg;

  broken = doc;
  broken["acrobot"]["episodes"][0]["terminals"][0] = 0;
  msg = parse_error_of(broken);
  EXPECT_TRUE(contains(msg, "terminals[0]") && contains(msg, "boolean")) << msg;

  broken = doc;
  broken["acrobot"]["episodes"][0]["n_steps"] = 3;
  msg = parse_error_of(broken);
  EXPECT_TRUE(contains(msg, "n_steps is 3")) << msg;

  broken = doc;
  broken["acrobot"].erase("episodes");
  msg = parse_error_of(broken);
  EXPECT_TRUE(contains(msg, "'episodes'")) << msg;

  EXPECT_FALSE(parse_error_of(json{{"header", 1}}).empty());
}

TEST(Traces, ATruncatedFileIsAParseErrorNamingTheFile) {
  const TempFile file(trace_text().substr(0, trace_text().size() / 2));
  try {
    envs::replay_trace_file(file.path());
    FAIL() << "no exception";
  } catch (const envs::ParseError& e) {
    const std::string msg = e.what();
    EXPECT_TRUE(contains(msg, file.path().string())) << msg;
    EXPECT_TRUE(contains(msg, "not valid JSON")) << msg;
  }
}

TEST(Traces, AFileWithAMissingFieldIsAParseErrorNamingTheFileAndField) {
  json doc = trace_doc();
  doc["mountaincar"]["episodes"][7].erase("rewards");
  const TempFile file(doc.dump());
  try {
    envs::replay_trace_file(file.path());
    FAIL() << "no exception";
  } catch (const envs::ParseError& e) {
    const std::string msg = e.what();
    EXPECT_TRUE(contains(msg, file.path().string())) << msg;
    EXPECT_TRUE(contains(msg, "mountaincar.episodes[7]: missing field 'rewards'")) << msg;
  }
}

TEST(Traces, AnUnreadableFileIsAParseErrorWithTheReason) {
  const std::filesystem::path missing = std::filesystem::temp_directory_path() / "msp_no_such_trace.json";
  try {
    envs::replay_trace_file(missing);
    FAIL() << "no exception";
  } catch (const envs::ParseError& e) {
    const std::string msg = e.what();
    EXPECT_TRUE(contains(msg, missing.string())) << msg;
    EXPECT_TRUE(contains(msg, "No such file")) << msg;
  }
  EXPECT_THROW(envs::replay_trace_file(std::filesystem::temp_directory_path()), envs::ParseError);
  const TempFile not_a_trace("{\"hello\": 1}");
  EXPECT_THROW(envs::replay_trace_file(not_a_trace.path()), envs::ParseError);
}

TEST(Traces, ARoundTripThroughAFileStillMatches) {
  // Dumping and re-reading must keep every double exact (shortest round-trip
  // printing in nlohmann::json, strtod on the way back).
  json doc = json::object();
  doc["header"] = trace_doc()["header"];
  doc["cartpole"] = trace_doc()["cartpole"];
  const TempFile file(doc.dump());
  const envs::ReplayReport report = envs::replay_trace_file(file.path());
  EXPECT_TRUE(report.ok());
  ASSERT_EQ(report.envs.size(), 1u);
  EXPECT_EQ(report.envs[0].worst_deviation, 0.0);
}

}  // namespace
