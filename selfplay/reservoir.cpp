#include "selfplay/reservoir.h"

#include <algorithm>

#include "selfplay/state_bytes.h"

namespace selfplay {

void Reservoir::offer(std::int64_t episode, const envs::Observation& s0, const envs::Observation& sT) {
  if (capacity_ <= 0) return;
  ++seen_;
  std::size_t slot;
  if (static_cast<int>(pairs_.size()) < capacity_) {
    pairs_.emplace_back();
    slot = pairs_.size() - 1;
  } else {
    const std::uint64_t j = rng_() % static_cast<std::uint64_t>(seen_);
    if (j >= static_cast<std::uint64_t>(capacity_)) return;
    slot = static_cast<std::size_t>(j);
  }
  Pair& p = pairs_[slot];
  p.episode = episode;
  if (s0.kind() == envs::ObsKind::Dense) {
    p.start.assign(s0.values().begin(), s0.values().end());
    p.end.assign(sT.values().begin(), sT.values().end());
  } else {
    p.start_idx.assign(s0.indices().begin(), s0.indices().end());
    p.end_idx.assign(sT.indices().begin(), sT.indices().end());
  }
}

std::string Reservoir::save_state() const {
  ByteWriter w;
  w.put<std::int64_t>(seen_);
  w.put<std::uint64_t>(pairs_.size());
  for (const auto& p : pairs_) {
    w.put<std::int64_t>(p.episode);
    w.put_span(p.start.data(), p.start.size());
    w.put_span(p.end.data(), p.end.size());
    w.put_span(p.start_idx.data(), p.start_idx.size());
    w.put_span(p.end_idx.data(), p.end_idx.size());
  }
  return w.take();
}

void Reservoir::load_state(const std::string& bytes, const std::string& section) {
  ByteReader r(bytes, section);
  const std::int64_t seen = r.get<std::int64_t>();
  const std::uint64_t n = r.get<std::uint64_t>();
  if (n > static_cast<std::uint64_t>(capacity_)) r.fail("more pairs than the reservoir holds");
  // Algorithm R keeps every episode until the reservoir is full, then
  // exactly `capacity` of them: any other count is a damaged checkpoint.
  const std::int64_t cap = std::max(capacity_, 0);
  if (seen < 0 || (cap == 0 && seen != 0) || n != static_cast<std::uint64_t>(std::min<std::int64_t>(seen, cap))) {
    r.fail("holds " + std::to_string(n) + " pairs after " + std::to_string(seen) + " episodes seen, not min(seen, " +
           std::to_string(cap) + ")");
  }
  std::vector<Pair> pairs(static_cast<std::size_t>(n));
  for (auto& pr : pairs) {
    pr.episode = r.get<std::int64_t>();
    r.get_vector(pr.start);
    r.get_vector(pr.end);
    r.get_vector(pr.start_idx);
    r.get_vector(pr.end_idx);
  }
  r.finish();
  restore(std::move(pairs), seen);
}

}  // namespace selfplay
