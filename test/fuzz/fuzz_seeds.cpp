// Writes seed inputs of the fuzz targets from real files:
//   fuzz_seeds OUT_DIR [REFERENCE_DIR]
//   OUT/checkpoint/  checkpoints written by Trainer::save_checkpoint (fresh,
//                    and after one batch) and a weight file (nn::save_weights)
// and, when REFERENCE_DIR (the folder of the golden traces,
// classic_control_traces.json and mazebase_lightkey_traces.json) is given:
//   OUT/trace/       the golden traces cut to a few episodes and steps each
//                    (a whole 2.5 MB trace is a slow seed; small inputs fuzz
//                    faster and reach the same code)
//   OUT/items/       every MazeBase trace episode's {width, height, items}
//
// scripts/fuzz.sh runs it without REFERENCE_DIR before every run, so the
// checkpoint seeds always have the current format. The trace and item seeds
// are committed in test/fuzz/corpus/ (test/fuzz/README.md says how they were
// made); the config seeds are configs/*.toml.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "fuzz/fuzz_util.h"
#include "nn/linear.h"
#include "nn/safetensors.h"
#include "selfplay/trainer.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json read_json(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return json::parse(in);
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

// A classic-control episode cut to its first n steps (ended by the step cap).
json cut_classic(const json& ep, std::size_t n) {
  json e = ep;
  const std::size_t steps = ep["actions"].size();
  if (steps <= n) return e;
  for (const char* k : {"actions", "states", "obs", "rewards", "terminals"}) {
    json a = json::array();
    for (std::size_t t = 0; t < n; ++t) a.push_back(ep[k][t]);
    e[k] = a;
  }
  e["n_steps"] = n;
  e["ended_by"] = "step_cap_" + std::to_string(n);
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::cerr << "usage: fuzz_seeds OUT_DIR [REFERENCE_DIR]\n";
    return 2;
  }
  const fs::path out = argv[1];
  try {
    fs::create_directories(out / "checkpoint");

    selfplay::Trainer trainer(msp_fuzz::checkpoint_config());
    trainer.save_checkpoint(out / "checkpoint" / "ckpt-0.safetensors", {{"log_bytes", 0}});
    selfplay::Observer none;
    trainer.run_batch(none);
    trainer.save_checkpoint(out / "checkpoint" / "ckpt-1.safetensors", {{"log_bytes", 1234}});
    nn::Linear lin(3, 2);
    nn::save_weights(lin, (out / "checkpoint" / "weights.safetensors").string(), {{"format", "pt"}});

    if (argc == 2) return 0;
    const fs::path reference = argv[2];
    for (const char* d : {"trace", "items"}) fs::create_directories(out / d);
    const json classic = read_json(reference / "classic_control_traces.json");
    int n = 0;
    for (const char* env : {"acrobot", "cartpole", "mountaincar"}) {
      const json& eps = classic[env]["episodes"];
      for (std::size_t i = 0; i < eps.size() && i < 2; ++i) {
        json doc;
        doc["header"] = json::object({{"format", classic["header"]["format"]}});
        doc[env]["episodes"] = json::array({cut_classic(eps[i], 4)});
        write_text(out / "trace" / ("classic-" + std::to_string(n++) + ".json"), doc.dump());
      }
    }
    const json maze = read_json(reference / "mazebase_lightkey_traces.json");
    const json& eps = maze["episodes"];
    for (std::size_t i = 0; i < eps.size(); ++i) {
      json it;
      it["width"] = eps[i]["width"];
      it["height"] = eps[i]["height"];
      it["items"] = eps[i]["items"];
      write_text(out / "items" / ("items-" + std::to_string(i) + ".json"), it.dump());
      if (i < 3) {
        json doc;
        for (const char* k : {"format_version", "actions", "vocabulary"}) doc[k] = maze[k];
        doc["meta"] = json::object();
        json ep = eps[i];
        ep.erase("display_initial_features_by_cell");
        json steps = json::array();
        for (std::size_t t = 0; t < ep["steps"].size() && t < 3; ++t) steps.push_back(ep["steps"][t]);
        ep["steps"] = steps;
        doc["episodes"] = json::array({ep});
        write_text(out / "trace" / ("mazebase-" + std::to_string(i) + ".json"), doc.dump());
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "fuzz_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
