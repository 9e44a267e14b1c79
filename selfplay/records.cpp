#include "selfplay/records.h"

#include <ostream>

#include <nlohmann/json.hpp>

namespace selfplay {

namespace {
using ordered = nlohmann::ordered_json;
}

std::string to_json_line(const TargetRecord& r) {
  ordered j;
  j["kind"] = "target";
  j["episode"] = r.episode;
  j["reward"] = r.reward;
  j["steps"] = r.steps;
  j["solved"] = r.solved;
  j["env_steps"] = r.env_steps;
  return j.dump();
}

std::string to_json_line(const SelfPlayRecord& r) {
  ordered j;
  j["kind"] = "selfplay";
  j["episode"] = r.episode;
  j["tA"] = r.tA;
  j["tB"] = r.tB;
  j["rA"] = r.rA;
  j["rB"] = r.rB;
  j["success"] = r.success;
  j["alice_stopped"] = r.alice_stopped;
  j["env_steps"] = r.env_steps;
  return j.dump();
}

std::string to_json_line(const UpdateRecord& r) {
  ordered j;
  j["kind"] = "update";
  j["agent"] = r.agent;
  j["update"] = r.update;
  j["target_episodes"] = r.target_episodes;
  j["episodes"] = r.episodes;
  j["steps"] = r.steps;
  j["loss"] = r.loss;
  j["actor_loss"] = r.actor_loss;
  j["critic_loss"] = r.critic_loss;
  j["entropy"] = r.entropy;
  j["grad_norm"] = r.grad_norm;
  return j.dump();
}

void JsonlWriter::on_target(const TargetRecord& r) { out_ << to_json_line(r) << '\n'; }
void JsonlWriter::on_selfplay(const SelfPlayRecord& r) { out_ << to_json_line(r) << '\n'; }
void JsonlWriter::on_update(const UpdateRecord& r) { out_ << to_json_line(r) << '\n'; }

}  // namespace selfplay
