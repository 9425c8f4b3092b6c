#pragma once
// Helpers shared by the test suite.

#include <string>
#include <vector>

#include <Eigen/Dense>

namespace wcs::testing {

/// ||a - b||_F / max(||b||_F, tiny): the relative error of a against the reference b.
double RelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

/// Absolute path of a file under the source tree, e.g. SourcePath("scenarios/paper-noisy.yaml").
std::string SourcePath(const std::string& relative);

/// Absolute path of a file under tests/data.
std::string TestDataPath(const std::string& relative);

/// Result of running a command through the shell.
struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< standard output
  std::string err;  ///< standard error
};

/// Runs the wcs executable with the given argument string (shell-quoted by the caller).
CommandResult RunWcs(const std::string& args);

/// A fresh empty directory under the system temporary directory, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// Whole contents of a file ("" if it cannot be read).
std::string ReadFile(const std::string& path);

/// The contents of every ```yaml fenced block of a Markdown document, in order.
std::vector<std::string> YamlBlocks(const std::string& doc);

}  // namespace wcs::testing
