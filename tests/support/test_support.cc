#include "tests/support/test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace wcs::testing {

double RelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

std::string SourcePath(const std::string& relative) { return std::string(WCS_SOURCE_DIR) + "/" + relative; }

std::string TestDataPath(const std::string& relative) { return std::string(WCS_TEST_DATA_DIR) + "/" + relative; }

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::vector<std::string> YamlBlocks(const std::string& doc) {
  std::vector<std::string> blocks;
  std::size_t pos = 0;
  while ((pos = doc.find("```yaml\n", pos)) != std::string::npos) {
    pos += 8;
    const std::size_t end = doc.find("```", pos);
    blocks.push_back(doc.substr(pos, end - pos));
    pos = end + 3;
  }
  return blocks;
}

CommandResult RunWcs(const std::string& args) {
  TempDir tmp;
  const std::string out = tmp / "stdout", err = tmp / "stderr";
  const std::string cmd = std::string("'") + WCS_BINARY + "' " + args + " >'" + out + "' 2>'" + err + "' </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

TempDir::TempDir() {
  std::string templ = (std::filesystem::temp_directory_path() / "wcs-test-XXXXXX").string();
  if (mkdtemp(templ.data()) == nullptr) std::abort();
  path_ = templ;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace wcs::testing
