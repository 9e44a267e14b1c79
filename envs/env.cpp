#include "envs/env.h"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace envs {

Observation::Observation(ObsKind kind, int dim, int capacity) : kind_(kind), dim_(dim) {
  if (dim < 0 || capacity < 0) throw Error("Observation: negative size");
  if (kind == ObsKind::Dense) {
    dense_.assign(static_cast<std::size_t>(dim), 0.0);
  } else {
    sparse_.assign(static_cast<std::size_t>(capacity), 0);
  }
}

void Observation::set_nnz(int nnz) {
  if (nnz < 0 || static_cast<std::size_t>(nnz) > sparse_.size()) {
    throw Error("Observation::set_nnz: " + std::to_string(nnz) + " exceeds capacity " + std::to_string(sparse_.size()));
  }
  nnz_ = nnz;
}

namespace {
void check_same(const Observation& a, const Observation& b, const char* fn) {
  if (a.kind() != b.kind() || a.dim() != b.dim()) {
    throw Error(std::string(fn) + ": observations differ in kind or size (" + std::to_string(a.dim()) + " vs " +
                std::to_string(b.dim()) + ")");
  }
}

// Size of the symmetric difference of two sorted index lists.
std::size_t symmetric_difference_size(std::span<const std::int32_t> a, std::span<const std::int32_t> b) {
  std::size_t i = 0, j = 0, diff = 0;
  while (i < a.size() && j < b.size()) {
    if (a[i] == b[j]) {
      ++i;
      ++j;
    } else if (a[i] < b[j]) {
      ++i;
      ++diff;
    } else {
      ++j;
      ++diff;
    }
  }
  return diff + (a.size() - i) + (b.size() - j);
}
}  // namespace

double distance(const Observation& a, const Observation& b) {
  check_same(a, b, "distance");
  if (a.kind() == ObsKind::SparseBinary) {
    return std::sqrt(static_cast<double>(symmetric_difference_size(a.indices(), b.indices())));
  }
  double s = 0.0;
  auto va = a.values();
  auto vb = b.values();
  for (std::size_t i = 0; i < va.size(); ++i) {
    const double d = va[i] - vb[i];
    s += d * d;
  }
  return std::sqrt(s);
}

bool equal(const Observation& a, const Observation& b) {
  check_same(a, b, "equal");
  if (a.kind() == ObsKind::SparseBinary) {
    auto ia = a.indices();
    auto ib = b.indices();
    return ia.size() == ib.size() && std::equal(ia.begin(), ia.end(), ib.begin());
  }
  auto va = a.values();
  auto vb = b.values();
  return std::equal(va.begin(), va.end(), vb.begin());
}

Observation Env::make_observation() const {
  const EnvInfo& i = info();
  return Observation(i.obs_kind, i.obs_dim, i.obs_kind == ObsKind::Dense ? 0 : i.max_obs_nnz);
}

long long EnvOptions::get_int(const std::string& key, long long def, long long lo, long long hi) const {
  auto it = values_.find(key);
  if (it == values_.end()) return def;
  const std::string& s = it->second;
  long long v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) {
    throw InvalidOption("option " + key + ": '" + s + "' is not an integer");
  }
  if (v < lo || v > hi) {
    throw InvalidOption("option " + key + ": " + s + " is out of range [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "]");
  }
  return v;
}

double EnvOptions::get_double(const std::string& key, double def, double lo, double hi) const {
  auto it = values_.find(key);
  if (it == values_.end()) return def;
  const std::string& s = it->second;
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v)) {
    throw InvalidOption("option " + key + ": '" + s + "' is not a finite number");
  }
  if (v < lo || v > hi) {
    throw InvalidOption("option " + key + ": " + s + " is out of range [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "]");
  }
  return v;
}

bool EnvOptions::get_bool(const std::string& key, bool def) const {
  auto it = values_.find(key);
  if (it == values_.end()) return def;
  const std::string& s = it->second;
  if (s == "true" || s == "1") return true;
  if (s == "false" || s == "0") return false;
  throw InvalidOption("option " + key + ": '" + s + "' is not a boolean (true/false)");
}

void EnvOptions::check_known(const std::string& env, const std::vector<std::string>& known) const {
  for (const auto& [k, v] : values_) {
    if (std::find(known.begin(), known.end(), k) == known.end()) {
      std::string allowed;
      for (const auto& n : known) allowed += (allowed.empty() ? "" : ", ") + n;
      throw InvalidOption(env + ": unknown option '" + k + "' (known: " + allowed + ")");
    }
  }
}

}  // namespace envs
