// io/: the ground floor's files, locks, child processes and zstd frames.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "io/error.h"
#include "io/file.h"
#include "io/lock.h"
#include "io/process.h"
#include "io/zstd.h"
#include "support/scratch_dir.h"

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// RLIMIT_FSIZE for this process for the guard's lifetime, SIGXFSZ ignored: a
// write past the limit fails with EFBIG, as a full disk fails with ENOSPC.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    ::getrlimit(RLIMIT_FSIZE, &old_);
    old_handler_ = ::signal(SIGXFSZ, SIG_IGN);
    const rlimit rl{bytes, old_.rlim_max};
    ::setrlimit(RLIMIT_FSIZE, &rl);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old_);
    ::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit old_{};
  sighandler_t old_handler_ = SIG_DFL;
};

TEST(IoFile, AtomicWriteReplacesWholeAndLeavesNoTemporary) {
  msp::test::ScratchDir d("io");
  const fs::path p = d.path() / "a.txt";
  io::write_text_atomically(p, "old\n");
  io::write_text_atomically(p, "new content\n");
  EXPECT_EQ(io::read_file(p), "new content\n");
  for (const auto& e : fs::directory_iterator(d.path())) {
    EXPECT_FALSE(io::is_atomic_write_temporary(e.path().filename().string())) << e.path();
  }
}

TEST(IoFile, FailedAtomicWriteKeepsTheOldFileAndRemovesItsTemporary) {
  msp::test::ScratchDir d("io");
  const fs::path p = d.path() / "a.txt";
  io::write_text_atomically(p, "old\n");
  {
    FileSizeLimit limit(1000);
    try {
      io::write_text_atomically(p, std::string(5000, 'x'));
      FAIL() << "a write past the file size limit succeeded";
    } catch (const io::Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("write failed"), std::string::npos) << what;
      EXPECT_NE(what.find("File too large"), std::string::npos) << what;
      EXPECT_NE(what.find(p.string()), std::string::npos) << what;
    }
  }
  EXPECT_EQ(io::read_file(p), "old\n");
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d.path())) ++files;
  EXPECT_EQ(files, 1) << "the temporary was left behind";
  EXPECT_TRUE(io::is_atomic_write_temporary(".a.txt.tmp.123.4"));
  EXPECT_FALSE(io::is_atomic_write_temporary("a.txt"));
}

TEST(IoFile, AppendFileRollsBackAFailedAppendToTheLastRecord) {
  msp::test::ScratchDir d("io");
  const fs::path p = d.path() / "log";
  io::AppendFile f(p, 0);
  f.append(std::string("one\n"));
  {
    FileSizeLimit limit(100);
    EXPECT_THROW(f.append(std::string(500, 'y')), io::Error);
  }
  EXPECT_EQ(f.size(), 4);
  EXPECT_EQ(slurp(p), "one\n");
  f.append(std::string("two\n"));
  EXPECT_EQ(slurp(p), "one\ntwo\n");
  // Reopened with a truncation: what is beyond is cut.
  io::AppendFile g(p, 4);
  EXPECT_EQ(slurp(p), "one\n");
}

TEST(IoFile, AppendFileNeverFollowsASymbolicLink) {
  msp::test::ScratchDir d("io");
  const fs::path target = d.path() / "target";
  std::ofstream(target) << "keep\n";
  fs::create_symlink(target, d.path() / "link");
  EXPECT_THROW(io::AppendFile(d.path() / "link", 0), io::Error);
  EXPECT_EQ(slurp(target), "keep\n");
}

TEST(IoFile, TailsAndLastLines) {
  msp::test::ScratchDir d("io");
  const fs::path p = d.path() / "t";
  EXPECT_EQ(io::complete_lines_size(p), 0);
  EXPECT_EQ(io::last_line(p), "");
  std::ofstream(p) << "a\nbb\n  \nccc";
  EXPECT_EQ(io::complete_lines_size(p), 8);
  EXPECT_EQ(io::last_line(p), "bb") << "the unterminated tail and the blank line are skipped";
  EXPECT_EQ(io::tail(p, 3), "ccc");
}

TEST(IoLock, ASecondHolderIsRefusedUntilTheFirstLetsGo) {
  msp::test::ScratchDir d("io");
  const fs::path p = d.path() / ".lock";
  EXPECT_FALSE(io::is_locked(p));
  {
    io::FileLock a(p, false);
    ASSERT_TRUE(a.held());
    // flock is per open file description: a second one in this process conflicts too.
    io::FileLock b(p, false);
    EXPECT_FALSE(b.held());
    EXPECT_TRUE(io::is_locked(p));
  }
  EXPECT_FALSE(io::is_locked(p));
  io::FileLock c(p, false);
  EXPECT_TRUE(c.held());
}

TEST(IoProcess, RunsWithoutAShellCapturesOutputAndReportsHowItEnded) {
  const fs::path sh = io::find_on_path("sh");
  ASSERT_FALSE(sh.empty());
  msp::test::ScratchDir d("io");
  io::CommandOptions o;
  o.cwd = d.path();
  const auto r = io::run_command({sh.string(), "-c", "pwd; echo err >&2; exit 3"}, o);
  EXPECT_TRUE(r.started);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.code(), 3);
  EXPECT_EQ(r.out, fs::canonical(d.path()).string() + "\n");
  EXPECT_EQ(r.err, "err\n");
  // An argument with shell syntax reaches the program as it is.
  const auto echo = io::run_command({sh.string(), "-c", "printf '%s' \"$0\"", "$(touch x); `y` 'z'"});
  EXPECT_EQ(echo.out, "$(touch x); `y` 'z'");
  const auto killed = io::run_command({sh.string(), "-c", "kill -TERM $$"});
  EXPECT_EQ(killed.signal, SIGTERM);
  EXPECT_EQ(killed.code(), 128 + SIGTERM);
  const auto missing = io::run_command({(d.path() / "no-such-program").string()});
  EXPECT_FALSE(missing.started);
  EXPECT_FALSE(missing.error.empty());
  // Much output: no pipe to fill up.
  const auto big = io::run_command({sh.string(), "-c", "head -c 300000 /dev/zero"});
  EXPECT_EQ(big.out.size(), 300000u);
  o.keep_stdout = false;
  EXPECT_EQ(io::run_command({sh.string(), "-c", "echo discarded"}, o).out, "");
  EXPECT_TRUE(io::find_on_path("no-such-program-here").empty());
}

std::string lines(int from, int to) {
  std::string s;
  for (int i = from; i < to; ++i) s += "{\"kind\":\"target\",\"episode\":" + std::to_string(i) + "}\n";
  return s;
}

TEST(IoZstd, ConcatenatedFramesDecodeToTheConcatenatedText) {
  const std::string a = lines(1, 500), b = lines(500, 900);
  const std::string framed = io::zstd_frame(a, 3) + io::zstd_frame(b, 3);
  EXPECT_TRUE(io::starts_like_zstd(framed));
  EXPECT_EQ(io::zstd_decompress(framed, "test"), a + b);
  const io::FrameWalk w = io::walk_frames(framed);
  ASSERT_EQ(w.frames.size(), 2u);
  EXPECT_EQ(w.frames[1].offset, w.frames[0].size);
  EXPECT_EQ(w.complete, static_cast<std::int64_t>(framed.size()));
  EXPECT_TRUE(w.stop.empty());
  // The same text and level give the same bytes (kill and resume rely on it).
  EXPECT_EQ(io::zstd_frame(a, 3), io::zstd_frame(a, 3));
}

TEST(IoZstd, TheFileReaderHandsOutOnlyWholeVerifiedFrames) {
  msp::test::ScratchDir d("io");
  const std::string a = lines(1, 400), b = lines(400, 800);
  const std::string fa = io::zstd_frame(a, 3), fb = io::zstd_frame(b, 3);
  const fs::path p = d.path() / "log.jsonl.zst";
  auto read_all = [&](bool* torn, std::int64_t* complete) {
    io::ZstdFileReader r(p);
    std::string text, piece;
    while (r.read(piece)) {
      text += piece;
      piece.clear();
    }
    *torn = r.torn();
    *complete = r.complete_bytes();
    return text;
  };
  bool torn = false;
  std::int64_t complete = 0;
  // Whole: both frames.
  std::ofstream(p, std::ios::binary) << fa << fb;
  EXPECT_EQ(read_all(&torn, &complete), a + b);
  EXPECT_FALSE(torn);
  EXPECT_EQ(complete, static_cast<std::int64_t>(fa.size() + fb.size()));
  // A torn last frame: not handed out, and said.
  std::ofstream(p, std::ios::binary) << fa << fb.substr(0, fb.size() / 2);
  EXPECT_EQ(read_all(&torn, &complete), a);
  EXPECT_TRUE(torn);
  EXPECT_EQ(complete, static_cast<std::int64_t>(fa.size()));
  EXPECT_EQ(io::walk_frames(io::read_file(p)).complete, static_cast<std::int64_t>(fa.size()));
  // A corrupted checksum (the frame's last four bytes): an error naming the file.
  std::string bad = fb;
  bad[bad.size() - 1] = static_cast<char>(bad[bad.size() - 1] ^ 0x5a);
  std::ofstream(p, std::ios::binary) << fa << bad;
  try {
    read_all(&torn, &complete);
    FAIL() << "a failed checksum was read";
  } catch (const io::Error& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  }
  // The tail: the last complete frame's text, without reading it all.
  std::ofstream(p, std::ios::binary) << fa << fb << fa.substr(0, 10);
  EXPECT_EQ(io::zstd_tail_text(p, 1), b);
  EXPECT_EQ(io::zstd_tail_text(p, b.size() + 1), a + b);
}

TEST(IoZstd, ASingleFrameMadeByTheZstdToolReads) {
  msp::test::ScratchDir d("io");
  const std::string text = lines(1, 3000);
  const fs::path plain = d.path() / "log.jsonl";
  std::ofstream(plain, std::ios::binary) << text;
  const std::string cmd = "zstd -q -19 '" + plain.string() + "' -o '" + plain.string() + ".zst'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "the zstd tool (Debian: zstd) is needed";
  io::ZstdFileReader r(fs::path(plain.string() + ".zst"));
  std::string all, piece;
  while (r.read(piece)) {
    all += piece;
    piece.clear();
  }
  EXPECT_EQ(all, text);
  EXPECT_FALSE(r.torn());
  const std::string end = io::zstd_tail_text(plain.string() + ".zst", 100);
  EXPECT_GE(end.size(), 100u);
  ASSERT_LE(end.size(), text.size());
  EXPECT_EQ(text.substr(text.size() - end.size()), end) << "the end of the text";
  if (end.size() < text.size()) {
    EXPECT_EQ(text[text.size() - end.size() - 1], '\n') << "cut at a line start";
  }
  // One frame bigger than the 4 MiB window the tail reader searches: decompressed whole.
  // (Hex digits of a linear congruential generator: 4 bits a byte, so 10 MB
  // of it stays above 4 MiB compressed.)
  std::string big;
  std::uint64_t x = 12345;
  const char* hex = "0123456789abcdef";
  while (big.size() < 10'000'000) {
    for (int k = 0; k < 64; ++k) {
      x = x * 6364136223846793005ULL + 1442695040888963407ULL;
      big += hex[(x >> 60) & 15];
    }
    big += '\n';
  }
  std::ofstream(plain, std::ios::binary | std::ios::trunc) << big;
  const std::string cmd2 = "zstd -q -1 -f '" + plain.string() + "' -o '" + plain.string() + ".zst'";
  ASSERT_EQ(std::system(cmd2.c_str()), 0);
  ASSERT_GT(fs::file_size(plain.string() + ".zst"), 0u);
  const std::string big_end = io::zstd_tail_text(plain.string() + ".zst", 1000);
  EXPECT_GE(big_end.size(), 1000u);
  EXPECT_EQ(big.substr(big.size() - big_end.size()), big_end);
  EXPECT_EQ(big[big.size() - big_end.size() - 1], '\n');
}

}  // namespace
