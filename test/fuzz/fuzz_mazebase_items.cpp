// libFuzzer target: the MazeBase item-list loader (parse_mazebase_items and
// MazeBaseLightKey::load_items), then every action on the loaded map with its
// observation and display, so a map the loader accepts must also be playable.
//
// Input: a JSON object {"width": W, "height": H, "items": [...]} (one episode
// of the MazeBase trace layout; other keys are ignored). Input that is not
// such an object is skipped: the JSON reader itself is not under test here.
//
// Allowed outcomes: success or envs::Error (ParseError, InvalidOption).
// Anything else is a finding.

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "envs/mazebase_lightkey.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json doc = nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (!doc.is_object()) return 0;
  const auto w = doc.find("width"), h = doc.find("height"), items = doc.find("items");
  if (w == doc.end() || h == doc.end() || items == doc.end() || !w->is_number_integer() || !h->is_number_integer()) {
    return 0;
  }
  try {
    const auto opts = envs::MazeBaseOptions()
                          .width(static_cast<int>(w->get<long long>() % 1000))
                          .height(static_cast<int>(h->get<long long>() % 1000));
    envs::MazeBaseLightKey env(opts);
    env.load_items(*items);
    std::vector<std::int32_t> obs(static_cast<std::size_t>(env.info().max_obs_nnz));
    for (int round = 0; round < 2; ++round) {
      for (int a = 0; a < envs::MazeBaseLightKey::kNumActions; ++a) {
        env.step(a);
        obs.resize(static_cast<std::size_t>(env.info().max_obs_nnz));
        env.observe_indices(obs);
        (void)env.display();
        (void)env.items();
      }
    }
  } catch (const envs::Error&) {
  }
  return 0;
}
