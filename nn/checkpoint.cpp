#include "nn/checkpoint.h"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <optional>
#include <set>
#include <system_error>
#include <type_traits>

#include <zlib.h>

#include "io/error.h"
#include "io/zstd.h"

namespace nn {
namespace {

// Note [checksum placement]
// The CRC-32 (zlib's, the one of gzip and PNG) covers every byte of the file.
// It has to live in the file it covers, so the writer puts it at a fixed
// place — the first `__metadata__` entry, which serialize() writes first in
// the header — computes the CRC with the 8 hex digits set to "00000000",
// then writes the digits. The reader checks that the header starts with
// kCrcPrefix, reads the digits, and recomputes the CRC with them replaced by
// zeros. A CRC-32 detects every error burst of up to 32 bits, so any change
// confined to one byte (or four adjacent ones) anywhere is caught; a change
// inside the digits themselves no longer matches the recomputed value.
constexpr std::string_view kCrcPrefix = R"({"__metadata__":{"msp.crc32":")";
constexpr std::size_t kCrcAt = 8 + kCrcPrefix.size();  // file offset of the digits
constexpr std::string_view kCrcZero = "00000000";

std::string in_quotes(const std::string& s) { return "'" + s + "'"; }

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? "none" : out;
}

template <class Map>
std::vector<std::string> keys_of(const Map& m) {
  std::vector<std::string> out;
  out.reserve(m.size());
  for (const auto& [k, v] : m) out.push_back(k);
  return out;
}

std::uint32_t crc_with_zeroed_digits(std::span<const unsigned char> bytes) {
  uLong crc = crc32_z(0L, Z_NULL, 0);
  crc = crc32_z(crc, bytes.data(), kCrcAt);
  crc = crc32_z(crc, reinterpret_cast<const unsigned char*>(kCrcZero.data()), kCrcZero.size());
  const std::size_t rest = kCrcAt + kCrcZero.size();
  crc = crc32_z(crc, bytes.data() + rest, bytes.size() - rest);
  return static_cast<std::uint32_t>(crc);
}

std::string hex8(std::uint32_t v) {
  static const char digits[] = "0123456789abcdef";
  std::string s(8, '0');
  for (int i = 7; i >= 0; --i, v >>= 4) s[static_cast<std::size_t>(i)] = digits[v & 0xF];
  return s;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;  // upper case is rejected: the writer emits lower case only
}

std::string hex_encode(const std::string& bytes) {
  static const char digits[] = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (const char c : bytes) {
    const auto b = static_cast<unsigned char>(c);
    out.push_back(digits[b >> 4]);
    out.push_back(digits[b & 0xF]);
  }
  return out;
}

std::optional<std::string> hex_decode(const std::string& hex) {
  if (hex.size() % 2 != 0) return std::nullopt;
  std::string out;
  out.reserve(hex.size() / 2);
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    const int hi = hex_digit(hex[i]), lo = hex_digit(hex[i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    out.push_back(static_cast<char>(hi * 16 + lo));
  }
  return out;
}

template <typename V>
std::string number_text(V v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form for double
  return std::string(buf, r.ptr);
}

// The whole of `text` as a V, or nothing.
template <typename V>
std::optional<V> parse_number(const std::string& text) {
  V v{};
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end) return std::nullopt;
  return v;
}

template <typename T>
constexpr safetensors::Dtype dtype_of() {
  return std::is_same_v<T, float> ? safetensors::Dtype::F32 : safetensors::Dtype::F64;
}

// A SafetensorsError message without its "safetensors: '<path>': " start
// when the path is the one a checkpoint message already names.
std::string inner(const SafetensorsError& e, const std::string& path) {
  const std::string what = e.what();
  const std::string start = "safetensors: " + in_quotes(path) + ": ";
  if (what.starts_with(start)) return what.substr(start.size());
  return what.starts_with("safetensors: ") ? what.substr(13) : what;
}

void check_part_name(const std::string& kind, const std::string& name) {
  if (name.empty()) throw CheckpointError("checkpoint: add_" + kind + ": the name must not be empty");
  if (name.find('/') != std::string::npos) {
    throw CheckpointError("checkpoint: add_" + kind + ": name " + in_quotes(name) +
                          " contains '/', which separates tensor name parts");
  }
}

void check_key_name(const std::string& setter, const std::string& name) {
  if (name.empty()) throw CheckpointError("checkpoint: " + setter + ": the name must not be empty");
}

}  // namespace

void Checkpoint::fail(const std::string& what) const {
  throw CheckpointError("checkpoint " + in_quotes(source_) + ": " + what);
}

template <typename T>
void Checkpoint::add_module(const std::string& name, const BasicModule<T>& module) {
  check_part_name("module", name);
  if (modules_.count(name) != 0) fail("add_module: a module named " + in_quotes(name) + " was already added");
  modules_[name] = safetensors::module_tensors(module);
}

template <typename T>
void Checkpoint::add_optimizer(const std::string& name, const optim::Optimizer<T>& optimizer) {
  check_part_name("optimizer", name);
  if (optimizers_.count(name) != 0) {
    fail("add_optimizer: an optimizer named " + in_quotes(name) + " was already added");
  }
  OptimizerState s;
  for (auto& [key, m] : optimizer.state()) s.state.emplace_back(key, safetensors::Tensor::matrix<T>(std::move(m)));
  s.lr = optimizer.lr();
  if (optimizer.num_param_groups() > 1) {
    for (std::size_t g = 0; g < optimizer.num_param_groups(); ++g) s.group_lrs.push_back(optimizer.lr(g));
  }
  optimizers_[name] = std::move(s);
}

// Note [scheduler entry]: a scheduler's state is a few numbers, so it is one
// metadata entry, "last_epoch=7;base_lrs=0.1,0.01;last_lr=0.05,0.005;" then
// its options by PyTorch's names ("step_size=3;gamma=0.5"), every number in
// its shortest round-trip form. A checkpoint without schedulers is the file
// it was before.
void Checkpoint::add_scheduler(const std::string& name, const optim::LRScheduler& scheduler) {
  check_part_name("scheduler", name);
  if (schedulers_.count(name) != 0) {
    fail("add_scheduler: a scheduler named " + in_quotes(name) + " was already added");
  }
  schedulers_[name] = scheduler.state_dict();
}

void Checkpoint::restore_scheduler(const std::string& name, optim::LRScheduler& scheduler) const {
  const auto it = schedulers_.find(name);
  if (it == schedulers_.end()) fail("restore_scheduler: no scheduler named " + in_quotes(name));
  try {
    scheduler.load_state_dict(it->second);
  } catch (const Error& e) {
    fail("scheduler " + in_quotes(name) + ": " + e.what());
  }
}

void Checkpoint::set_counter(const std::string& name, std::int64_t value) {
  check_key_name("set_counter", name);
  counters_[name] = value;
}

void Checkpoint::set_blob(const std::string& name, std::string bytes) {
  check_key_name("set_blob", name);
  blobs_[name] = std::move(bytes);
}

void Checkpoint::set_meta(const std::string& name, std::string text) {
  check_key_name("set_meta", name);
  meta_[name] = std::move(text);
}

std::vector<unsigned char> Checkpoint::to_bytes() const { return serialize_for(source_); }

std::vector<unsigned char> Checkpoint::serialize_for(const std::string& target) const {
  auto fail = [&](const std::string& what) { throw CheckpointError("checkpoint " + in_quotes(target) + ": " + what); };
  safetensors::Metadata md;
  md.emplace_back("msp.crc32", std::string(kCrcZero));  // must stay first: Note [checksum placement]
  md.emplace_back("msp.format", kFormat);
  md.emplace_back("msp.version", std::to_string(kVersion));
  for (const auto& [name, tensors] : modules_) md.emplace_back("module." + name, std::to_string(tensors.size()));
  for (const auto& [name, o] : optimizers_) {
    md.emplace_back("optimizer." + name, std::to_string(o.state.size()));
    md.emplace_back("lr." + name, number_text(o.lr));
    // Only an optimizer with several parameter groups has lrs.<o>, so the
    // files of one-group optimizers are those of before.
    if (!o.group_lrs.empty()) {
      std::string list;
      for (const double lr : o.group_lrs) list += (list.empty() ? "" : ",") + number_text(lr);
      md.emplace_back("lrs." + name, list);
    }
  }
  for (const auto& [name, st] : schedulers_) {
    auto list = [](const std::vector<double>& v) {
      std::string out;
      for (const double x : v) out += (out.empty() ? "" : ",") + number_text(x);
      return out;
    };
    std::string text =
        "last_epoch=" + number_text(st.last_epoch) + ";base_lrs=" + list(st.base_lrs) + ";last_lr=" + list(st.last_lr);
    for (const auto& [option, value] : st.options) text += ";" + option + "=" + number_text(value);
    md.emplace_back("scheduler." + name, text);
  }
  for (const auto& [name, v] : counters_) md.emplace_back("counter." + name, number_text(v));
  for (const auto& [name, b] : blobs_) md.emplace_back("blob." + name, hex_encode(b));
  for (const auto& [name, t] : meta_) md.emplace_back("meta." + name, t);

  safetensors::NamedTensors tensors;
  for (const auto& [name, section] : modules_) {
    for (const auto& [p, t] : section) tensors.emplace_back("module/" + name + "/" + p, t);
  }
  for (const auto& [name, o] : optimizers_) {
    for (const auto& [k, t] : o.state) tensors.emplace_back("optim/" + name + "/" + k, t);
  }

  std::vector<unsigned char> bytes;
  try {
    bytes = safetensors::serialize(tensors, md);
  } catch (const SafetensorsError& e) {
    fail(inner(e, target));
  }
  if (bytes.size() < kCrcAt + kCrcZero.size() ||
      std::memcmp(bytes.data() + 8, kCrcPrefix.data(), kCrcPrefix.size()) != 0) {
    fail("internal error: the header does not start with the checksum entry");  // serialize() broke its contract
  }
  const std::string digits = hex8(crc_with_zeroed_digits(bytes));
  std::copy(digits.begin(), digits.end(), bytes.begin() + static_cast<std::ptrdiff_t>(kCrcAt));
  return bytes;
}

void Checkpoint::save(const std::string& path) const {
  std::vector<unsigned char> bytes = serialize_for(path);
  if (path.ends_with(".zst")) {
    // Note [compressed checkpoints]: the safetensors bytes as one zstd frame;
    // `zstd -d` gives the standard file back.
    const std::string framed =
        io::zstd_frame(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), kCompressionLevel);
    bytes.assign(framed.begin(), framed.end());
  }
  try {
    safetensors::write_file_atomically(path, bytes);
  } catch (const SafetensorsError& e) {
    throw CheckpointError("checkpoint " + in_quotes(path) + ": save failed: " + inner(e, path));
  }
}

Checkpoint Checkpoint::load(const std::string& path) {
  std::vector<unsigned char> bytes;
  try {
    bytes = safetensors::read_file(path);
  } catch (const SafetensorsError& e) {
    throw CheckpointError("checkpoint " + in_quotes(path) + ": " + inner(e, path));
  }
  if (io::starts_like_zstd(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()))) {
    std::string text;
    try {
      text = io::zstd_decompress(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path);
    } catch (const io::Error& e) {
      throw CheckpointError("checkpoint " + in_quotes(path) +
                            ": not a whole zstd frame (truncated or corrupted?): " + e.what());
    }
    bytes.assign(text.begin(), text.end());
  }
  return from_bytes(bytes, path);
}

// Step 1 of from_bytes: the checksum first, so that a corrupted file is
// reported as such. parse() succeeded, so the header is a complete JSON text;
// a header that starts with kCrcPrefix holds the digits' closing quote inside it.
void Checkpoint::verify_checksum(std::span<const unsigned char> bytes,
                                 const std::map<std::string, std::string>& md) const {
  const std::uint64_t header_end =
      8 + (bytes[0] | std::uint64_t{bytes[1]} << 8 | std::uint64_t{bytes[2]} << 16 | std::uint64_t{bytes[3]} << 24 |
           std::uint64_t{bytes[4]} << 32 | std::uint64_t{bytes[5]} << 40 | std::uint64_t{bytes[6]} << 48 |
           std::uint64_t{bytes[7]} << 56);
  const bool has_crc = header_end >= kCrcAt + kCrcZero.size() + 1 &&
                       std::memcmp(bytes.data() + 8, kCrcPrefix.data(), kCrcPrefix.size()) == 0 &&
                       bytes[kCrcAt + kCrcZero.size()] == '"';
  if (!has_crc) {
    const auto f = md.find("msp.format");
    if (f == md.end() || f->second != kFormat) {
      fail(std::string("not an msp checkpoint: __metadata__ has no msp.format = '") + kFormat + "'");
    }
    const auto v = md.find("msp.version");
    if (v != md.end() && v->second != std::to_string(kVersion)) {
      fail("format version " + in_quotes(v->second) + " is not supported (this build reads version " +
           std::to_string(kVersion) + ")");
    }
    fail("msp.crc32 is not the first __metadata__ entry (file corrupted or not written by msp)");
  }
  const std::string stored(reinterpret_cast<const char*>(bytes.data() + kCrcAt), kCrcZero.size());
  std::uint32_t stored_crc = 0;
  for (const char c : stored) {
    const int d = hex_digit(c);
    if (d < 0) fail("msp.crc32 " + in_quotes(stored) + " is not 8 lower-case hex digits (file corrupted)");
    stored_crc = stored_crc << 4 | static_cast<std::uint32_t>(d);
  }
  const std::uint32_t computed = crc_with_zeroed_digits(bytes);
  if (computed != stored_crc) {
    fail("checksum mismatch: msp.crc32 is " + stored + " but the file's CRC-32 is " + hex8(computed) +
         "; the file is corrupted");
  }
}

// Step 2: format and version.
void Checkpoint::check_format(const std::map<std::string, std::string>& md) const {
  const auto entry = [&](const char* key) {
    const auto e = md.find(key);
    return e == md.end() ? std::string() : e->second;
  };
  if (entry("msp.format") != kFormat) {
    fail(std::string("not an msp checkpoint: __metadata__ has no msp.format = '") + kFormat + "'");
  }
  const std::string version = entry("msp.version");
  if (version != std::to_string(kVersion)) {
    fail("format version " + in_quotes(version) + " is not supported (this build reads version " +
         std::to_string(kVersion) + ")");
  }
}

// Step 3, an optimizer's lrs.<name>: its parameter groups' rates, "0.1,0.01"
// (only an optimizer with several groups has one).
std::vector<double> Checkpoint::read_group_lrs(const std::string& what, const std::string& value) const {
  std::vector<double> list;
  std::size_t at = 0;
  while (true) {
    const std::size_t comma = value.find(',', at);
    const std::string item = value.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    const auto lr = parse_number<double>(item);
    if (!lr) fail(what + "value " + in_quotes(value) + " is not a comma-separated list of numbers");
    list.push_back(*lr);
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  if (list.size() < 2) fail(what + "a list of group rates needs at least 2");
  return list;
}

// Step 3, a scheduler.<name> entry (Note [scheduler entry]).
optim::SchedulerState Checkpoint::read_scheduler_state(const std::string& what, const std::string& value) const {
  std::vector<std::pair<std::string, std::string>> items;
  std::size_t at = 0;
  while (at <= value.size()) {
    const std::size_t semi = std::min(value.find(';', at), value.size());
    const std::string item = value.substr(at, semi - at);
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) fail(what + "item " + in_quotes(item) + " is not name=value");
    items.emplace_back(item.substr(0, eq), item.substr(eq + 1));
    at = semi + 1;
  }
  if (items.size() < 3 || items[0].first != "last_epoch" || items[1].first != "base_lrs" ||
      items[2].first != "last_lr") {
    fail(what + "a scheduler entry starts last_epoch=...;base_lrs=...;last_lr=...");
  }
  optim::SchedulerState st;
  const auto epoch = parse_number<std::int64_t>(items[0].second);
  if (!epoch) fail(what + "last_epoch " + in_quotes(items[0].second) + " is not a 64-bit integer");
  st.last_epoch = *epoch;
  auto numbers = [&](const std::pair<std::string, std::string>& item) {
    std::vector<double> v;
    std::size_t from = 0;
    while (from <= item.second.size()) {
      const std::size_t comma = std::min(item.second.find(',', from), item.second.size());
      const auto x = parse_number<double>(item.second.substr(from, comma - from));
      if (!x) fail(what + item.first + " " + in_quotes(item.second) + " is not a comma-separated list of numbers");
      v.push_back(*x);
      from = comma + 1;
    }
    return v;
  };
  st.base_lrs = numbers(items[1]);
  st.last_lr = numbers(items[2]);
  for (std::size_t i = 3; i < items.size(); ++i) {
    const auto x = parse_number<double>(items[i].second);
    if (!x) fail(what + items[i].first + " " + in_quotes(items[i].second) + " is not a number");
    st.options.emplace_back(items[i].first, *x);
  }
  return st;
}

// Step 3: one __metadata__ entry other than the three of the format.
void Checkpoint::read_metadata_entry(const std::string& key, const std::string& value, PartCounts& parts) {
  const auto dot = key.find('.');
  const std::string kind = key.substr(0, dot == std::string::npos ? key.size() : dot);
  const std::string name = dot == std::string::npos ? std::string() : key.substr(dot + 1);
  const std::string what = "__metadata__ " + in_quotes(key) + ": ";
  static const std::set<std::string> kinds = {"module",    "optimizer", "lr",   "lrs",
                                              "scheduler", "counter",   "blob", "meta"};
  if (dot == std::string::npos || kinds.count(kind) == 0) fail(what + "unknown key");
  if (name.empty()) fail(what + "empty name");
  const bool part = kind == "module" || kind == "optimizer" || kind == "lr" || kind == "lrs" || kind == "scheduler";
  if (part && name.find('/') != std::string::npos) fail(what + "the name contains '/'");
  if (kind == "module" || kind == "optimizer") {
    const auto count = parse_number<std::uint64_t>(value);
    if (!count) fail(what + "value " + in_quotes(value) + " is not a tensor count");
    (kind == "module" ? parts.modules : parts.optimizers)[name] = *count;
  } else if (kind == "lr") {
    const auto lr = parse_number<double>(value);
    if (!lr) fail(what + "value " + in_quotes(value) + " is not a number");
    parts.lrs[name] = *lr;
  } else if (kind == "lrs") {
    parts.group_lrs[name] = read_group_lrs(what, value);
  } else if (kind == "scheduler") {
    schedulers_[name] = read_scheduler_state(what, value);
  } else if (kind == "counter") {
    const auto v = parse_number<std::int64_t>(value);
    if (!v) fail(what + "value " + in_quotes(value) + " is not a 64-bit integer");
    counters_[name] = *v;
  } else if (kind == "blob") {
    auto b = hex_decode(value);
    if (!b) fail(what + "value is not lower-case hex");
    blobs_[name] = std::move(*b);
  } else {  // meta
    meta_[name] = value;
  }
}

// Step 3, whole: every entry, then the modules and optimizers they name
// (each optimizer with its lr).
Checkpoint::PartCounts Checkpoint::read_metadata(const safetensors::Metadata& metadata) {
  PartCounts parts;
  for (const auto& [key, value] : metadata) {
    if (key == "msp.crc32" || key == "msp.format" || key == "msp.version") continue;
    read_metadata_entry(key, value, parts);
  }
  for (const auto& [name, n] : parts.modules) modules_[name];
  for (const auto& [name, n] : parts.optimizers) {
    const auto lr = parts.lrs.find(name);
    if (lr == parts.lrs.end()) fail("optimizer " + in_quotes(name) + " has no lr." + name + " entry");
    optimizers_[name].lr = lr->second;
  }
  for (const auto& [name, lr] : parts.lrs) {
    if (parts.optimizers.count(name) == 0) fail("lr." + name + " has no optimizer." + name + " entry");
  }
  for (auto& [name, list] : parts.group_lrs) {
    if (parts.optimizers.count(name) == 0) fail("lrs." + name + " has no optimizer." + name + " entry");
    optimizers_[name].group_lrs = list;
  }
  return parts;
}

// Step 4: the tensors, each into the module or optimizer its name gives,
// and as many in each as __metadata__ counts.
void Checkpoint::read_tensors(safetensors::NamedTensors& tensors, const PartCounts& parts) {
  for (auto& [tname, t] : tensors) {
    const auto slash = tname.find('/');
    const auto second = slash == std::string::npos ? std::string::npos : tname.find('/', slash + 1);
    const std::string kind = tname.substr(0, slash == std::string::npos ? 0 : slash);
    if (second == std::string::npos || (kind != "module" && kind != "optim") || second + 1 == tname.size()) {
      fail("unexpected tensor " + in_quotes(tname) +
           " (tensors are named module/<module>/<parameter> or optim/<optimizer>/<state>)");
    }
    const std::string part = tname.substr(slash + 1, second - slash - 1);
    std::string rest = tname.substr(second + 1);
    if (kind == "module") {
      const auto m = modules_.find(part);
      if (m == modules_.end()) fail("tensor " + in_quotes(tname) + " belongs to no module in __metadata__");
      m->second.emplace_back(std::move(rest), std::move(t));
    } else {
      const auto o = optimizers_.find(part);
      if (o == optimizers_.end()) fail("tensor " + in_quotes(tname) + " belongs to no optimizer in __metadata__");
      o->second.state.emplace_back(std::move(rest), std::move(t));
    }
  }
  for (const auto& [name, n] : parts.modules) {
    if (modules_[name].size() != n) {
      fail("module " + in_quotes(name) + " should have " + std::to_string(n) + " tensors but the file holds " +
           std::to_string(modules_[name].size()));
    }
  }
  for (const auto& [name, n] : parts.optimizers) {
    if (optimizers_[name].state.size() != n) {
      fail("optimizer " + in_quotes(name) + " should have " + std::to_string(n) + " tensors but the file holds " +
           std::to_string(optimizers_[name].state.size()));
    }
  }
}

Checkpoint Checkpoint::from_bytes(std::span<const unsigned char> bytes, const std::string& source) {
  Checkpoint ck;
  ck.source_ = source;

  safetensors::File file;
  try {
    file = safetensors::parse(bytes, source);
  } catch (const SafetensorsError& e) {
    ck.fail("not a valid safetensors file (truncated or corrupted?): " + inner(e, source));
  }
  std::map<std::string, std::string> md;
  for (auto& [k, v] : file.metadata) md.emplace(k, v);  // keys are unique: parse() rejects duplicates

  ck.verify_checksum(bytes, md);
  ck.check_format(md);
  const PartCounts parts = ck.read_metadata(file.metadata);
  ck.read_tensors(file.tensors, parts);
  return ck;
}

template <typename T>
void Checkpoint::restore_module(const std::string& name, BasicModule<T>& module) const {
  const auto m = modules_.find(name);
  if (m == modules_.end()) fail("no module named " + in_quotes(name) + " (modules: " + join(module_names()) + ")");
  try {
    safetensors::assign_parameters(module, m->second, /*allow_cast=*/false,
                                   "checkpoint " + in_quotes(source_) + ": module " + in_quotes(name) + ": ");
  } catch (const SafetensorsError& e) {
    throw CheckpointError(e.what());
  }
}

template <typename T>
void Checkpoint::restore_optimizer(const std::string& name, optim::Optimizer<T>& optimizer) const {
  const auto o = optimizers_.find(name);
  if (o == optimizers_.end()) {
    fail("no optimizer named " + in_quotes(name) + " (optimizers: " + join(optimizer_names()) + ")");
  }
  optim::NamedMatrices<T> state;
  for (const auto& [key, t] : o->second.state) {
    if (t.dtype() != dtype_of<T>()) {
      fail("optimizer " + in_quotes(name) + ": state " + in_quotes(key) + " is " +
           std::string(safetensors::dtype_name(t.dtype())) + " but the optimizer holds " +
           std::string(safetensors::dtype_name(dtype_of<T>())));
    }
    state.emplace_back(key, t.template value<T>());
  }
  // Checked before anything changes: a group count that differs.
  const std::vector<double>& group_lrs = o->second.group_lrs;
  if (!group_lrs.empty() && group_lrs.size() != optimizer.num_param_groups()) {
    fail("optimizer " + in_quotes(name) + " was saved with " + std::to_string(group_lrs.size()) +
         " parameter groups but has " + std::to_string(optimizer.num_param_groups()));
  }
  try {
    optimizer.load_state(state);
  } catch (const Error& e) {
    fail("optimizer " + in_quotes(name) + ": " + e.what());
  }
  if (group_lrs.empty()) {
    optimizer.set_lr(o->second.lr);
    return;
  }
  for (std::size_t g = 0; g < group_lrs.size(); ++g) optimizer.set_lr(g, group_lrs[g]);
}

std::int64_t Checkpoint::counter(const std::string& name) const {
  const auto c = counters_.find(name);
  if (c == counters_.end())
    fail("no counter named " + in_quotes(name) + " (counters: " + join(keys_of(counters_)) + ")");
  return c->second;
}

const std::string& Checkpoint::blob(const std::string& name) const {
  const auto b = blobs_.find(name);
  if (b == blobs_.end()) fail("no blob named " + in_quotes(name) + " (blobs: " + join(keys_of(blobs_)) + ")");
  return b->second;
}

const std::string& Checkpoint::meta(const std::string& name) const {
  const auto m = meta_.find(name);
  if (m == meta_.end()) fail("no meta entry named " + in_quotes(name) + " (meta: " + join(keys_of(meta_)) + ")");
  return m->second;
}

std::vector<std::string> Checkpoint::module_names() const { return keys_of(modules_); }
std::vector<std::string> Checkpoint::optimizer_names() const { return keys_of(optimizers_); }

template void Checkpoint::add_module<float>(const std::string&, const BasicModule<float>&);
template void Checkpoint::add_module<double>(const std::string&, const BasicModule<double>&);
template void Checkpoint::add_optimizer<float>(const std::string&, const optim::Optimizer<float>&);
template void Checkpoint::add_optimizer<double>(const std::string&, const optim::Optimizer<double>&);
template void Checkpoint::restore_module<float>(const std::string&, BasicModule<float>&) const;
template void Checkpoint::restore_module<double>(const std::string&, BasicModule<double>&) const;
template void Checkpoint::restore_optimizer<float>(const std::string&, optim::Optimizer<float>&) const;
template void Checkpoint::restore_optimizer<double>(const std::string&, optim::Optimizer<double>&) const;

// --- finding the newest checkpoint ------------------------------------------------

bool natural_less(const std::string& a, const std::string& b) {
  auto is_digit = [](char c) { return c >= '0' && c <= '9'; };
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (is_digit(a[i]) && is_digit(b[j])) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && is_digit(a[ie])) ++ie;
      while (je < b.size() && is_digit(b[je])) ++je;
      std::size_t is = i, js = j;  // skip leading zeros
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  if (i == a.size() && j == b.size()) return a < b;  // equal as numbers ("ck-01", "ck-1"): stay a strict order
  return i == a.size();                              // a proper prefix sorts first
}

LatestCheckpoint find_latest_checkpoint(const std::string& dir, const std::string& suffix) {
  namespace fs = std::filesystem;
  std::vector<std::string> names;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) throw CheckpointError("find_latest_checkpoint: cannot list " + in_quotes(dir) + ": " + ec.message());
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code type_ec;
    if (name.empty() || name[0] == '.' || !(name.ends_with(suffix) || name.ends_with(suffix + ".zst")) ||
        !it->is_regular_file(type_ec)) {
      continue;
    }
    names.push_back(name);
  }
  if (ec) throw CheckpointError("find_latest_checkpoint: cannot list " + in_quotes(dir) + ": " + ec.message());
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) { return natural_less(b, a); });

  LatestCheckpoint out;
  for (const auto& name : names) {
    const std::string path = (fs::path(dir) / name).string();
    try {
      out.checkpoint = Checkpoint::load(path);
      return out;
    } catch (const CheckpointError& e) {
      out.skipped.push_back({path, e.what()});
    }
  }
  return out;
}

}  // namespace nn
