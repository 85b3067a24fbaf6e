#pragma once
// Running the built `ldvcal` binary from a CLI test: its exit status, stdout and stderr. Needs
// LDVCAL_CLI (the binary's path, a compile definition of the test target).

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "io/io_test_util.h"

namespace ldvcal::test {

struct CliResult {
  int status = -1;
  std::string out, err;
  /// stderr split at its newlines (no empty last line for a trailing newline).
  std::vector<std::string> ErrLines() const {
    std::vector<std::string> lines;
    std::size_t start = 0;
    while (start < err.size()) {
      const std::size_t end = err.find('\n', start);
      lines.push_back(err.substr(start, end == std::string::npos ? std::string::npos : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return lines;
  }
};

/// Runs the ldvcal binary with `args` (paths without spaces), capturing stdout and stderr in
/// files of `scratch` that are removed afterwards.
inline CliResult RunCli(const ScratchDir& scratch, const std::string& args) {
  static int counter = 0;
  const std::string out = scratch.File("stdout_" + std::to_string(counter));
  const std::string err = scratch.File("stderr_" + std::to_string(counter++));
  const std::string command = std::string(LDVCAL_CLI) + " " + args + " >" + out + " 2>" + err;
  const int raw = std::system(command.c_str());
  CliResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

}  // namespace ldvcal::test
