// io/sha256: FIPS 180-4's published vectors, streaming in odd pieces, and
// agreement with coreutils' sha256sum (the tool a reader checks an archive with).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>

#include "io/error.h"
#include "io/sha256.h"

namespace {

TEST(Sha256, PublishedVectors) {
  EXPECT_EQ(io::sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(io::sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(io::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(io::sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, StreamingInAnyPiecesGivesTheWholeDigest) {
  std::mt19937 gen(7);
  std::string text(10000, '\0');
  for (char& c : text) c = static_cast<char>(gen() & 0xff);
  const std::string whole = io::sha256_hex(text);
  for (std::size_t piece : {1, 3, 55, 56, 63, 64, 65, 127, 4096}) {
    io::Sha256 s;
    for (std::size_t i = 0; i < text.size(); i += piece) s.update(std::string_view(text).substr(i, piece));
    EXPECT_EQ(s.hex(), whole) << "pieces of " << piece;
  }
  // Lengths around the padding boundary (55, 56 and 64 bytes need one or two final blocks).
  EXPECT_NE(io::sha256_hex(text.substr(0, 55)), io::sha256_hex(text.substr(0, 56)));
}

TEST(Sha256, FileDigestAgreesWithSha256sum) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("msp-sha256-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path f = dir / "data.bin";
  {
    std::ofstream out(f, std::ios::binary);
    std::mt19937 gen(11);
    for (int i = 0; i < 200003; ++i) out.put(static_cast<char>(gen() & 0xff));
  }
  const std::string mine = io::sha256_file_hex(f);
  std::string theirs;
  if (FILE* p = popen(("sha256sum '" + f.string() + "'").c_str(), "r")) {
    char buf[128] = {};
    if (std::fgets(buf, sizeof buf, p) != nullptr) theirs = std::string(buf).substr(0, 64);
    pclose(p);
  }
  std::filesystem::remove_all(dir);
  ASSERT_EQ(theirs.size(), 64u) << "sha256sum (coreutils) did not run";
  EXPECT_EQ(mine, theirs);
  EXPECT_THROW(io::sha256_file_hex(dir / "missing"), io::Error);
}

}  // namespace
