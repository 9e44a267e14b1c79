// LibTorch speed anchor for `msp bench` (docs/performance.md, "The anchors").
//
// The C++ twin of pytorch_anchor.py: the same workloads, environments, ops and
// loss, through LibTorch's C++ API instead of Python. One process is one
// measurement; it prints ONE JSON line in msp bench's units.
//
//   libtorch_anchor --workload acrobot-target|maze-target|maze-memory
//                   [--mode train|infer] [--seconds S] [--warmup S] [--threads N] [--seed N]
//                   [--set KEY=VALUE ...]
//
// `--set` overrides one of the workload's sizes with msp's key, as
// pytorch_anchor.py's --set does (Note [the anchors' --set] there): applied
// after the workload's own values, in order; any other key, a malformed
// pair, a bad value or a key the workload does not have exits 2 with one
// line naming it. The JSON line records the overrides as "set".
//
// Note [what the anchors keep from the reference]
// The paper's reference code (PyTorch 0.3.1) evaluates the agent once per
// environment step on a dense batch-1 input, samples from Categorical(probs),
// keeps every step's graph until the batch's loss, and takes one backward and
// one Adam step per batch. That is the work measured here; msp does the same
// arithmetic in a different way (sparse inputs, no graph in the rollout, one
// batched re-evaluation per update), and the ratio of the two is what
// docs/performance.md quotes. Categorical is spelled out as its ops
// (normalise, multinomial, log of the clamped probability), which is what
// torch.distributions.Categorical runs without argument validation.
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <torch/torch.h>

namespace {

constexpr double kGamma = 0.99;
constexpr double kCriticLambda = 0.1;
constexpr double kLr = 1e-3;
constexpr double kRewardScale = 0.1;

struct Args {
  std::string workload;
  std::string mode = "train";
  double seconds = 10.0;
  double warmup = 1.0;
  int threads = 1;
  std::uint64_t seed = 1;
  std::vector<std::string> sets;  // `--set` pairs, in order
};

[[noreturn]] void usage_error(const std::string& what) {
  std::cerr << "libtorch_anchor: " << what
            << "\nusage: libtorch_anchor --workload acrobot-target|maze-target|maze-memory [--mode train|infer]"
               " [--seconds S] [--warmup S] [--threads N] [--seed N] [--set KEY=VALUE ...]\n";
  std::exit(2);
}

double parse_number(const std::string& flag, const std::string& v, double lo, double hi) {
  std::size_t used = 0;
  double x = 0.0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || !(x >= lo && x <= hi)) {
    usage_error(flag + " wants a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'");
  }
  return x;
}

Args parse_args(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") usage_error("help");
    if (i + 1 >= argc) usage_error(flag + " needs a value");
    const std::string v = argv[++i];
    if (flag == "--workload" || flag == "-w") {
      if (v != "acrobot-target" && v != "maze-target" && v != "maze-memory")
        usage_error("unknown workload '" + v + "'");
      a.workload = v;
    } else if (flag == "--mode") {
      if (v != "train" && v != "infer") usage_error("--mode wants train or infer, got '" + v + "'");
      a.mode = v;
    } else if (flag == "--seconds") {
      a.seconds = parse_number(flag, v, 0.0, 1e6);
    } else if (flag == "--warmup") {
      a.warmup = parse_number(flag, v, 0.0, 1e6);
    } else if (flag == "--threads") {
      a.threads = static_cast<int>(parse_number(flag, v, 0, 256));
    } else if (flag == "--seed") {
      a.seed = static_cast<std::uint64_t>(parse_number(flag, v, 0, 9e15));
    } else if (flag == "--set") {
      a.sets.push_back(v);
    } else {
      usage_error("unknown option " + flag);
    }
  }
  if (a.workload.empty()) usage_error("--workload is required");
  return a;
}

/// The workload's shape, as msp bench's workload_config sets it.
struct Spec {
  bool acrobot = false;
  int obs_dim = 0;  // D; the input is 2D wide
  int actions = 0;  // Bob's; Alice has one more (STOP, last)
  int features = 0;
  int batch = 0;
  int target_cap = 0;
  bool selfplay = false;
  int t_max = 80;
  int target_ratio = 4;
};

Spec workload_spec(const std::string& name) {
  Spec s;
  if (name == "acrobot-target") {
    s.acrobot = true, s.obs_dim = 6, s.actions = 3, s.features = 10, s.batch = 1, s.target_cap = 1000;
  } else {
    s.obs_dim = 7800, s.actions = 11, s.features = 50, s.batch = 256, s.target_cap = 50;
    s.selfplay = name == "maze-memory";
  }
  return s;
}

/// One line naming the pair and what is wrong with it; exit code 2, as msp bench.
[[noreturn]] void set_error(const std::string& pair, const std::string& what) {
  std::cerr << "libtorch_anchor: --set " << pair << ": " << what << "\n";
  std::exit(2);
}

/// The keys of msp's configuration the workloads have (pytorch_anchor.py's
/// SET_KEYS, Note [the anchors' --set] there), with the Spec field each sets
/// and its largest value; the smallest is 1.
struct SetKey {
  const char* key;
  int Spec::*field;
  bool selfplay_only;
  int max;
};
constexpr int kIntMax = std::numeric_limits<int>::max();
const SetKey kSetKeys[] = {
    {"batch_size", &Spec::batch, false, kIntMax},
    {"network.features", &Spec::features, false, 100000},
    {"target_max_steps", &Spec::target_cap, false, kIntMax},
    {"selfplay.t_max", &Spec::t_max, true, kIntMax},
    {"schedule.target_ratio", &Spec::target_ratio, true, kIntMax},
};

/// Applies `--set KEY=VALUE` pairs to `spec` in order (the last of a key
/// wins); returns the overrides, sorted by key.
std::map<std::string, int> apply_sets(const std::string& name, Spec& spec, const std::vector<std::string>& pairs) {
  std::map<std::string, int> sets;
  for (const std::string& pair : pairs) {
    const std::size_t eq = pair.find('=');
    if (eq == std::string::npos || eq == 0) set_error("'" + pair + "'", "expected KEY=VALUE");
    const std::string key = pair.substr(0, eq);
    std::string text = pair.substr(eq + 1);
    const SetKey* k = nullptr;
    for (const SetKey& c : kSetKeys) {
      if (key == c.key) k = &c;
    }
    if (!k) {
      set_error(pair, "the anchors do not model " + key +
                          " (they take batch_size, network.features, target_max_steps, selfplay.t_max, "
                          "schedule.target_ratio)");
    }
    if (k->selfplay_only && !spec.selfplay) {
      set_error(pair, key + " does not apply to " + name + " (it has no self-play; only maze-memory does)");
    }
    if (text.size() >= 2 && text.front() == '"' && text.back() == '"') text = text.substr(1, text.size() - 2);
    const std::size_t first = !text.empty() && text[0] == '-' ? 1 : 0;
    if (first == text.size() || text.find_first_not_of("0123456789", first) != std::string::npos) {
      set_error(pair, key + ": '" + text + "' is not an integer");
    }
    // Compare as a decimal string's value without overflow: more than 10
    // significant digits (leading zeros do not count, as for from_chars in
    // msp and int() in Python) is out of range whatever they are.
    const std::size_t significant = text.find_first_not_of('0', first);
    const std::size_t digits = significant == std::string::npos ? 0 : text.size() - significant;
    const long long value = digits > 10 ? (first ? -1 : std::numeric_limits<long long>::max()) : std::stoll(text);
    if (value < 1 || value > k->max) {
      set_error(pair, key + ": " + text + " must lie in [1, " + std::to_string(k->max) + "]");
    }
    spec.*(k->field) = static_cast<int>(value);
    sets[key] = static_cast<int>(value);
  }
  return sets;
}

/// The overrides as a JSON object, keys sorted (as pytorch_anchor.py prints them).
std::string sets_json(const std::map<std::string, int>& sets) {
  std::string out = "{";
  for (const auto& [key, value] : sets) {
    out += (out.size() > 1 ? ", \"" : "\"") + key + "\": " + std::to_string(value);
  }
  return out + "}";
}

// --- environments ------------------------------------------------------------

using Rng = std::mt19937_64;

/// gym's Acrobot-v1 physics ("book" equations), one RK4 step of 0.2 s per action.
class Acrobot {
 public:
  using State = std::vector<double>;  // theta1, theta2, dtheta1, dtheta2

  explicit Acrobot(Rng& rng) : rng_(rng), s_(4, 0.0) {}

  void reset() {
    std::uniform_real_distribution<double> u(-0.1, 0.1);
    for (double& x : s_) x = u(rng_);
  }
  std::vector<float> observe() const {
    return {static_cast<float>(std::cos(s_[0])), static_cast<float>(std::sin(s_[0])),
            static_cast<float>(std::cos(s_[1])), static_cast<float>(std::sin(s_[1])),
            static_cast<float>(s_[2]),           static_cast<float>(s_[3])};
  }
  /// Returns the reward; sets `terminal`.
  double step(int action, bool& terminal) {
    const double tau = action - 1.0, h = kDt;
    auto shifted = [](const State& s, const State& k, double f) {
      State o(4);
      for (int i = 0; i < 4; ++i) o[i] = s[i] + f * k[i];
      return o;
    };
    const State k1 = derivative(s_, tau);
    const State k2 = derivative(shifted(s_, k1, h / 2), tau);
    const State k3 = derivative(shifted(s_, k2, h / 2), tau);
    const State k4 = derivative(shifted(s_, k3, h), tau);
    State n(4);
    for (int i = 0; i < 4; ++i) n[i] = s_[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    for (int i = 0; i < 2; ++i) n[i] = wrap(n[i]);
    n[2] = std::clamp(n[2], -4 * M_PI, 4 * M_PI);
    n[3] = std::clamp(n[3], -9 * M_PI, 9 * M_PI);
    s_ = n;
    terminal = -std::cos(n[0]) - std::cos(n[1] + n[0]) > 1.0;
    return terminal ? 0.0 : -1.0;
  }

 private:
  static constexpr double kDt = 0.2;
  static double wrap(double x) {
    const double r = std::fmod(x + M_PI, 2 * M_PI);
    return (r < 0 ? r + 2 * M_PI : r) - M_PI;
  }
  static State derivative(const State& s, double tau) {
    // Link lengths, masses, centres of mass, inertias as gym: 1, 1, 1, 0.5, 0.5, 1, 1.
    const double m1 = 1, m2 = 1, l1 = 1, lc1 = 0.5, lc2 = 0.5, i1 = 1, i2 = 1, g = 9.8;
    const double t1 = s[0], t2 = s[1], w1 = s[2], w2 = s[3];
    const double d1 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * std::cos(t2)) + i1 + i2;
    const double d2 = m2 * (lc2 * lc2 + l1 * lc2 * std::cos(t2)) + i2;
    const double phi2 = m2 * lc2 * g * std::cos(t1 + t2 - M_PI / 2);
    const double phi1 = -m2 * l1 * lc2 * w2 * w2 * std::sin(t2) - 2 * m2 * l1 * lc2 * w2 * w1 * std::sin(t2) +
                        (m1 * lc1 + m2 * l1) * g * std::cos(t1 - M_PI / 2) + phi2;
    const double a2 =
        (tau + d2 / d1 * phi1 - m2 * l1 * lc2 * w1 * w1 * std::sin(t2) - phi2) / (m2 * lc2 * lc2 + i2 - d2 * d2 / d1);
    const double a1 = -(d2 * a2 + phi1) / d1;
    return {w1, w2, a1, a2};
  }

  Rng& rng_;
  State s_;
};

/// A grid of LightKey's size, as pytorch_anchor.py's GridMaze: 10 x 10 cells
/// x 78 channels, one agent and 39 items (item 0 the goal), 40 ones per state.
class GridMaze {
 public:
  static constexpr int kSide = 10, kChannels = 78, kItems = 39;
  struct Item {
    int cell, channel;
  };
  struct Snapshot {
    int agent, t;
    std::vector<Item> items;
  };

  explicit GridMaze(Rng& rng) : rng_(rng) {}

  void reset() {
    std::uniform_int_distribution<int> cell(0, kSide * kSide - 1), channel(2, kChannels - 1);
    agent_ = cell(rng_);
    do {
      goal_ = cell(rng_);
    } while (goal_ == agent_);
    items_.assign(1, Item{goal_, 1});
    for (int i = 1; i < kItems; ++i) {
      const int c = cell(rng_);
      items_.push_back(Item{c, channel(rng_)});
    }
    t_ = 0;
  }
  /// The indices of the state's ones (cell * 78 + channel).
  std::vector<std::int64_t> observe() const {
    std::vector<std::int64_t> idx;
    idx.reserve(kItems + 1);
    idx.push_back(static_cast<std::int64_t>(agent_) * kChannels);
    for (const Item& it : items_) idx.push_back(static_cast<std::int64_t>(it.cell) * kChannels + it.channel);
    return idx;
  }
  Snapshot snapshot() const { return {agent_, t_, items_}; }
  void restore(const Snapshot& s) { agent_ = s.agent, t_ = s.t, items_ = s.items; }

  double step(int action, bool& terminal) {
    int y = agent_ / kSide, x = agent_ % kSide;
    if (action == 0) {
      y = std::max(y - 1, 0);
    } else if (action == 1) {
      y = std::min(y + 1, kSide - 1);
    } else if (action == 2) {
      x = std::max(x - 1, 0);
    } else if (action == 3) {
      x = std::min(x + 1, kSide - 1);
    } else if (action < 10) {
      Item& it = items_[static_cast<std::size_t>(1 + (action + t_) % (kItems - 1))];
      it.channel = 2 + (it.channel - 1) % (kChannels - 2);
    }
    agent_ = y * kSide + x;
    ++t_;
    terminal = agent_ == goal_;
    return terminal ? 1.0 : -0.1;
  }

 private:
  Rng& rng_;
  int agent_ = 0, goal_ = 0, t_ = 0;
  std::vector<Item> items_;
};

// --- the agent -------------------------------------------------------------------

/// features -> relu -> [h ; m] -> actor, critic (docs/selfplay.md's agent).
struct NetImpl : torch::nn::Module {
  NetImpl(int in, int features, int actions, bool memory)
      : features(register_module("features", torch::nn::Linear(in, features))),
        actor(register_module("actor", torch::nn::Linear(memory ? 2 * features : features, actions))),
        critic(register_module("critic", torch::nn::Linear(memory ? 2 * features : features, 1))) {}

  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x, const torch::Tensor& m) {
    torch::Tensor h = torch::relu(features(x));
    if (m.defined()) h = torch::cat({h, m}, 1);
    return {actor(h), critic(h)};
  }

  torch::nn::Linear features, actor, critic;
};
TORCH_MODULE(Net);

/// One episode's log-probabilities, values and rewards.
struct Trace {
  std::vector<torch::Tensor> logp, value;
  std::vector<double> reward;
};

/// One agent: its network, its optimizer and the loss of the current batch.
struct Learner {
  Learner(int in, int features, int actions, bool memory)
      : net(in, features, actions, memory), opt(net->parameters(), torch::optim::AdamOptions(kLr)) {}

  /// actor + lambda * critic of one episode (returns not normalised: the paper preset).
  void add(const Trace& tr) {
    if (tr.reward.empty()) return;
    const auto T = static_cast<std::int64_t>(tr.reward.size());
    std::vector<float> ret(static_cast<std::size_t>(T));
    double g = 0.0;
    for (std::int64_t t = T - 1; t >= 0; --t) {
      g = tr.reward[static_cast<std::size_t>(t)] + kGamma * g;
      ret[static_cast<std::size_t>(t)] = static_cast<float>(g);
    }
    const torch::Tensor r = torch::from_blob(ret.data(), {T}, torch::kFloat32).clone();
    const torch::Tensor logp = torch::cat(tr.logp);
    const torch::Tensor v = torch::cat(tr.value).view({-1});
    const torch::Tensor actor = -(logp * (r - v.detach())).sum();
    const torch::Tensor critic =
        torch::nn::functional::smooth_l1_loss(v, r, torch::nn::functional::SmoothL1LossFuncOptions(torch::kSum));
    const torch::Tensor l = actor + kCriticLambda * critic;
    loss = loss.defined() ? loss + l : l;
  }
  void update(int batch) {
    if (!loss.defined()) return;
    // zero_grad(set_to_none=True) as the Python anchor; LibTorch 1.13's
    // zero_grad() has no such flag and zeroes in place.
    for (torch::Tensor& p : net->parameters()) p.mutable_grad() = torch::Tensor();
    (loss / batch).backward();
    opt.step();
    loss = torch::Tensor();
  }

  Net net;
  torch::optim::Adam opt;
  torch::Tensor loss;
};

// --- the workload ------------------------------------------------------------------

class Workload {
 public:
  Workload(const Spec& spec, const Args& args)
      : spec_(spec),
        train_(args.mode == "train"),
        rng_(args.seed),
        acrobot_(rng_),
        maze_(rng_),
        bob_(2 * spec.obs_dim, spec.features, spec.actions, false) {
    if (spec_.selfplay) {
      alice_ = std::make_unique<Learner>(2 * spec.obs_dim, spec.features, spec.actions + 1, true);
      lstm_ = torch::nn::LSTMCell(spec.features, spec.features);
      mem_h_ = torch::zeros({1, spec.features});
      mem_c_ = torch::zeros({1, spec.features});
    }
  }

  /// One cycle of msp bench (docs/performance.md); returns its environment steps.
  std::int64_t cycle() {
    torch::AutoGradMode grad(train_);
    std::int64_t steps = 0;
    const int B = spec_.batch;
    if (spec_.selfplay) {
      for (int i = 0; i < B; ++i) steps += selfplay_episode();
      if (train_) {
        alice_->update(B);
        bob_.update(B);
      }
      for (int k = 0; k < spec_.target_ratio; ++k) {
        for (int i = 0; i < B; ++i) steps += target_episode();
        if (train_) bob_.update(B);
      }
    } else {
      for (int i = 0; i < B; ++i) steps += target_episode();
      if (train_) bob_.update(B);
    }
    return steps;
  }

 private:
  using Obs = std::vector<std::int64_t>;

  /// The dense [1 x 2D] input [s ; g] of the maze; g null = zeros.
  torch::Tensor maze_input(const Obs& s, const Obs* g) const {
    torch::Tensor x = torch::zeros({1, 2 * spec_.obs_dim});
    float* p = x.data_ptr<float>();
    for (std::int64_t i : s) p[i] = 1.0f;
    if (g) {
      for (std::int64_t i : *g) p[i + spec_.obs_dim] = 1.0f;
    }
    return x;
  }
  torch::Tensor acrobot_input(const std::vector<float>& s) const {
    torch::Tensor x = torch::zeros({1, 2 * spec_.obs_dim});
    std::copy(s.begin(), s.end(), x.data_ptr<float>());
    return x;
  }

  int act(Learner& who, const torch::Tensor& x, const torch::Tensor& m, Trace* trace) {
    auto [logits, v] = who.net->forward(x, m);
    // Categorical(probs=softmax(logits)): normalise, sample, log of the clamped probability.
    torch::Tensor probs = torch::softmax(logits, -1);
    probs = probs / probs.sum(-1, true);
    const torch::Tensor a = torch::multinomial(probs, 1, true);
    if (trace) {
      const double eps = std::numeric_limits<float>::epsilon();
      trace->logp.push_back(torch::log(probs.clamp(eps, 1 - eps)).gather(-1, a).view({-1}));
      trace->value.push_back(v);
    }
    return static_cast<int>(a.item<std::int64_t>());
  }

  std::int64_t target_episode() {
    Trace tr;
    Trace* rec = train_ ? &tr : nullptr;
    int steps = 0;
    bool done = false;
    if (spec_.acrobot) {
      acrobot_.reset();
      std::vector<float> s = acrobot_.observe();
      while (steps < spec_.target_cap && !done) {
        const int a = act(bob_, acrobot_input(s), {}, rec);
        tr.reward.push_back(acrobot_.step(a, done));
        ++steps;
        s = acrobot_.observe();
      }
    } else {
      maze_.reset();
      Obs s = maze_.observe();
      while (steps < spec_.target_cap && !done) {
        const int a = act(bob_, maze_input(s, nullptr), {}, rec);
        tr.reward.push_back(maze_.step(a, done));
        ++steps;
        s = maze_.observe();
      }
    }
    if (train_) bob_.add(tr);
    return steps;
  }

  /// Repeat mode (docs/selfplay.md): Alice until STOP or t_max, Bob from s0 towards sT.
  std::int64_t selfplay_episode() {
    const int t_max = spec_.t_max, stop = spec_.actions;
    maze_.reset();
    const Obs s0 = maze_.observe();
    const GridMaze::Snapshot start = maze_.snapshot();
    Trace ta, tb;
    int tA = 0, tB = 0;
    std::int64_t steps = 0;
    bool ignored = false;
    Obs s = s0;
    while (tA < t_max) {
      const int a = act(*alice_, maze_input(s, &s0), mem_h_, train_ ? &ta : nullptr);
      ++tA;
      if (a == stop) break;
      maze_.step(a, ignored);
      ++steps;
      s = maze_.observe();
    }
    const Obs sT = s;
    maze_.restore(start);
    s = maze_.observe();
    while (s != sT && tA + tB < t_max) {
      const int a = act(bob_, maze_input(s, &sT), {}, train_ ? &tb : nullptr);
      ++tB;
      maze_.step(a, ignored);
      ++steps;
      s = maze_.observe();
    }
    if (train_) {
      ta.reward.assign(static_cast<std::size_t>(tA), 0.0);
      ta.reward.back() = kRewardScale * std::max(0, tB - tA);
      alice_->add(ta);
      tb.reward.assign(static_cast<std::size_t>(tB), 0.0);
      if (tB > 0) tb.reward.back() = -kRewardScale * tB;
      bob_.add(tb);
    }
    {
      torch::NoGradGuard no_grad;  // memory.grad = detach: the summary is a constant
      const torch::Tensor e = torch::relu(alice_->net->features(maze_input(s0, &sT)));
      std::tie(mem_h_, mem_c_) = lstm_(e, std::make_tuple(mem_h_, mem_c_));
    }
    return steps;
  }

  Spec spec_;
  bool train_;
  Rng rng_;
  Acrobot acrobot_;
  GridMaze maze_;
  Learner bob_;
  std::unique_ptr<Learner> alice_;
  torch::nn::LSTMCell lstm_{nullptr};
  torch::Tensor mem_h_, mem_c_;
};

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string json_string(const char* s) {
  std::string out = "\"";
  for (const char* p = s ? s : ""; *p; ++p) {
    if (*p == '"' || *p == '\\') out += '\\';
    out += *p;
  }
  return out + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse_args(argc, argv);
  Spec spec = workload_spec(args.workload);
  const std::map<std::string, int> sets = apply_sets(args.workload, spec, args.sets);
  if (args.threads > 0) at::set_num_threads(args.threads);
  torch::manual_seed(args.seed);
  Workload wl(spec, args);

  const Clock::time_point w0 = Clock::now();
  do {  // warm-up: whole cycles, at least one
    wl.cycle();
  } while (seconds_since(w0) < args.warmup);

  std::int64_t steps = 0, cycles = 0;
  const double cpu0 = process_cpu_seconds();
  const Clock::time_point t0 = Clock::now();
  double elapsed = 0.0;
  do {
    steps += wl.cycle();
    ++cycles;
    elapsed = seconds_since(t0);
  } while (elapsed < args.seconds);
  const double cpu = process_cpu_seconds() - cpu0;

  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  double load[1] = {-1.0};
  if (getloadavg(load, 1) != 1) load[0] = -1.0;
  char line[1024];
  std::snprintf(line, sizeof line,
                "{\"impl\": \"libtorch\", \"version\": \"%s\", \"workload\": \"%s\", \"mode\": \"%s\", "
                "\"steps_per_s\": %.1f, \"ms_per_step\": %.9g, \"steps\": %lld, \"cycles\": %lld, "
                "\"elapsed_s\": %.4f, \"threads\": %d, \"seed\": %llu, \"warmup_s\": %g, \"cpu_s\": %.4f, "
                "\"steps_per_cpu_s\": %.1f, \"max_rss_mb\": %.1f, \"loadavg_1m\": %.2f, ",
                TORCH_VERSION, args.workload.c_str(), args.mode.c_str(), static_cast<double>(steps) / elapsed,
                1000.0 * elapsed / static_cast<double>(steps), static_cast<long long>(steps),
                static_cast<long long>(cycles), elapsed, at::get_num_threads(),
                static_cast<unsigned long long>(args.seed), args.warmup, cpu,
                cpu > 0 ? static_cast<double>(steps) / cpu : 0.0, static_cast<double>(ru.ru_maxrss) / 1024.0, load[0]);
  std::cout << line << "\"ld_library_path\": " << json_string(std::getenv("LD_LIBRARY_PATH"))
            << ", \"set\": " << sets_json(sets) << "}" << std::endl;
  return 0;
}
