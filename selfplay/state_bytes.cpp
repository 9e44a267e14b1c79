#include "selfplay/state_bytes.h"

#include <algorithm>
#include <sstream>

namespace selfplay {

std::string save_rng_state(const std::mt19937_64& rng) {
  std::ostringstream os;
  os << rng;
  return os.str();
}

void load_rng_state(std::mt19937_64& rng, const std::string& text, const std::string& what) {
  std::istringstream is(text);
  std::mt19937_64 read;
  is >> read;
  if (!is) throw Error("checkpoint: the " + what + " random state is malformed");
  rng = read;
}

std::string save_rng_state(const envs::Rng& rng) {
  ByteWriter w;
  const envs::Rng::State s = rng.state();
  w.put_span(s.mt.data(), s.mt.size());
  w.put<std::uint32_t>(s.index);
  return w.take();
}

void load_rng_state(envs::Rng& rng, const std::string& bytes, const std::string& what) {
  ByteReader r(bytes, what);
  std::vector<std::uint32_t> mt;
  r.get_vector(mt);
  envs::Rng::State s;
  if (mt.size() != s.mt.size()) r.fail("expected " + std::to_string(envs::Rng::kStateWords) + " state words");
  std::copy(mt.begin(), mt.end(), s.mt.begin());
  s.index = r.get<std::uint32_t>();
  if (s.index > envs::Rng::kStateWords) r.fail("state index out of range");
  r.finish();
  rng.set_state(s);
}

}  // namespace selfplay
