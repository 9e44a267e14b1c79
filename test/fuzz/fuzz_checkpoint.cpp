// libFuzzer target: the safetensors parser, the checkpoint loader and
// Trainer::load_checkpoint (everything `msp train --resume` does with a file).
//
// Every input is tried twice: as is, and with its msp.crc32 digits recomputed.
// Without the second pass almost every mutation would stop at the checksum,
// and the checks behind it (metadata, tensor counts, restoring modules,
// optimizers, random states, memory and reservoir sections) would never see
// a malformed value. A bug there is reachable by a file that some other tool
// wrote with a valid checksum.
//
// Allowed outcomes: success, or an exception of the loaders' documented types
// (nn::Error: SafetensorsError, CheckpointError; selfplay::Error). Anything
// else, an uncaught exception of another type included, is a finding.

#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <span>
#include <string_view>
#include <vector>

#include "fuzz/fuzz_util.h"
#include "nn/checkpoint.h"
#include "nn/safetensors.h"
#include "selfplay/trainer.h"

namespace {

// docs/checkpoints.md "Checksum": the digits sit at file bytes [38, 46).
constexpr std::string_view kPrefix = "{\"__metadata__\":{\"msp.crc32\":\"";
constexpr std::size_t kDigits = 8 + kPrefix.size();

bool fix_crc(std::vector<unsigned char>& b) {
  if (b.size() < kDigits + 8 || std::memcmp(b.data() + 8, kPrefix.data(), kPrefix.size()) != 0) return false;
  std::memset(b.data() + kDigits, '0', 8);
  const uLong crc = crc32(crc32(0L, Z_NULL, 0), b.data(), static_cast<uInt>(b.size()));
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08lx", static_cast<unsigned long>(crc & 0xffffffffUL));
  std::memcpy(b.data() + kDigits, hex, 8);
  return true;
}

void load(std::span<const unsigned char> bytes) {
  try {
    nn::safetensors::parse(bytes, "<fuzz>");
  } catch (const nn::Error&) {
  }
  nn::Checkpoint ck;
  try {
    ck = nn::Checkpoint::from_bytes(bytes, "<fuzz>");
  } catch (const nn::Error&) {
    return;
  }
  try {
    selfplay::Trainer trainer(msp_fuzz::checkpoint_config());
    trainer.load_checkpoint(ck);
  } catch (const nn::Error&) {
  } catch (const selfplay::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  load({data, size});
  std::vector<unsigned char> fixed(data, data + size);
  if (fix_crc(fixed)) load(fixed);
  return 0;
}
