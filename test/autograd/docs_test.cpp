// docs/autograd.md lists every public op: each function template declared in
// autograd/ops.h, autograd/sparse.h and autograd/factory.h must appear there as `name(`, and
// every test the document names as gradchecking an op must exist.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

namespace {

std::filesystem::path source_dir() {
  const char* env = std::getenv("MSP_SOURCE_DIR");
  return env != nullptr ? std::filesystem::path(env) : std::filesystem::path(MSP_SOURCE_DIR);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// Names of the ops a header declares: `BasicTensor<T> name(` after a
/// `template <typename T>` (operators are aliases of named ops, not counted).
std::set<std::string> declared_ops(const std::string& header) {
  // `template <typename T = float>` and `template <typename T = float, class
  // URBG>` are the factories' forms.
  static const std::regex decl(
      R"(template\s*<typename T(?: = float)?(?:, class URBG)?>\s*(?:\n\s*)?BasicTensor<T>\s+([a-z_][a-z0-9_]*)\s*\()");
  std::set<std::string> names;
  for (std::sregex_iterator it(header.begin(), header.end(), decl), end; it != end; ++it) names.insert((*it)[1]);
  return names;
}

TEST(AutogradDocs, ListsEveryPublicOp) {
  const std::string doc = slurp(source_dir() / "docs/autograd.md");
  std::set<std::string> ops;
  for (const char* h : {"autograd/ops.h", "autograd/sparse.h", "autograd/factory.h"}) {
    const std::set<std::string> found = declared_ops(slurp(source_dir() / h));
    EXPECT_FALSE(found.empty()) << "no op found in " << h << ": has the declaration style changed?";
    ops.insert(found.begin(), found.end());
  }
  // A floor, so that a regex that silently stops matching cannot pass.
  EXPECT_GE(ops.size(), 31u);
  for (const std::string& op : ops) {
    EXPECT_NE(doc.find("`" + op + "("), std::string::npos) << "docs/autograd.md does not list " << op;
  }
}

TEST(AutogradDocs, EveryNamedTestExists) {
  const std::string doc = slurp(source_dir() / "docs/autograd.md");
  std::string tests;
  for (const auto& entry : std::filesystem::directory_iterator(source_dir() / "test/autograd")) {
    if (entry.path().extension() == ".cpp") tests += slurp(entry.path());
  }
  static const std::regex named(
      R"(`(OpsGradcheck|SparseMatmul|SparseLinear|SparseSolve|Gradcheck|Allocator|Factories|TorchGolden)\.([A-Za-z0-9_]+)`)");
  int count = 0;
  for (std::sregex_iterator it(doc.begin(), doc.end(), named), end; it != end; ++it, ++count) {
    const std::string test = "TEST(" + (*it)[1].str() + ", " + (*it)[2].str() + ")";
    EXPECT_NE(tests.find(test), std::string::npos) << "docs/autograd.md names " << (*it)[0] << ", which is not a test";
  }
  EXPECT_GE(count, 20);
}

}  // namespace
