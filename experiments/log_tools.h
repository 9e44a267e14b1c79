#pragma once
/// `msp log`: reading a run's log as text, checking it against its
/// checkpoint, and compressing plain logs in place (docs/report.md, "The
/// log").

#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

namespace experiments {

/// The log file a `msp log` argument names: a run folder's log, or the file
/// itself. InputError if there is none.
std::filesystem::path log_argument(const std::filesystem::path& run_or_file);

/// Writes the text of a log or exploration file (plain, framed, or one frame
/// of the `zstd` tool) to `out`, as it decompresses; returns the bytes
/// written. LogError for a corrupt frame, naming the file and the offset.
std::int64_t cat_log(const std::filesystem::path& file, std::ostream& out);

/// What `msp log check` found.
struct LogCheck {
  std::filesystem::path file;
  bool compressed = false;
  std::int64_t bytes = 0;               ///< the file's size
  std::int64_t frames = 0;              ///< complete frames (compressed)
  std::int64_t lines = 0;               ///< complete lines
  std::int64_t target_lines = 0;        ///< of which "target" lines
  std::int64_t torn_bytes = 0;          ///< after the last complete frame (or line)
  std::string corrupt;                  ///< the first frame that does not decode, or ""
  std::string checkpoint;               ///< the newest valid checkpoint's file name, or ""
  std::int64_t checkpoint_offset = -1;  ///< the log offset it records
  std::int64_t checkpoint_lines = -1;   ///< complete lines before that offset
  std::string checkpoint_format;        ///< the log format it was written with ("jsonl" before checkpoints said)
  std::vector<std::string> notes;       ///< things worth saying that are no problem
  std::vector<std::string> problems;    ///< one sentence each; empty when all is well
};

/// Reads the run's whole log, every frame's checksum verified, and holds it
/// against the newest valid checkpoint (its offset must be a frame or line
/// boundary within the file) and, for a finished run, the summary (its
/// target episodes). InputError if `run` is not a run folder.
LogCheck check_log(const std::filesystem::path& run);

/// What `msp log compress` did.
struct CompressReport {
  int compressed = 0;                              ///< run folders whose plain files were replaced
  int skipped_running = 0;                         ///< their lock was held: left alone
  int skipped_unfinished = 0;                      ///< no summary.json: their checkpoints record plain offsets
  std::int64_t bytes_before = 0, bytes_after = 0;  ///< of the files replaced
  std::vector<std::string> notes;                  ///< one line per run folder left alone or repaired
};

/// Turns every plain log.jsonl and exploration.jsonl of the finished run
/// folders under `dir` into the framed format (Note [compressing in place]).
CompressReport compress_logs(const std::filesystem::path& dir);

}  // namespace experiments
