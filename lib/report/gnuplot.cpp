// gnuplot through /bin/sh (std::system): the one place the library starts a program. Exit
// status 127 is the shell's "command not found" (POSIX sh, "Command Search and Execution").

#include "ldvcal/report/gnuplot.h"

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace ldvcal::report {
namespace {

constexpr int kShellCommandNotFound = 127;
constexpr int kShellCommandNotExecutable = 126;

// The first line of gnuplot's output that reads like an error or a warning (a missing data file
// is a warning, followed by the error "No data in plot"), else its last non-empty line.
std::string FirstErrorLine(const std::string& log_path) {
  std::ifstream log(log_path);
  std::string line, last;
  while (std::getline(log, line)) {
    if (line.find_first_not_of(" \t\r^") == std::string::npos) continue;
    if (line.find("rror") != std::string::npos || line.find("arning") != std::string::npos ||
        line.find("not found") != std::string::npos ||
        line.find("unknown") != std::string::npos) {
      return line;
    }
    last = line;
  }
  return last;
}

}  // namespace

std::string ShellQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

GnuplotStatus RunGnuplot(const std::string& gnuplot_command, const std::string& directory,
                         const std::string& script_name) {
  GnuplotStatus status;
  const std::string log_name = script_name + ".log";
  status.log_path = (std::filesystem::path(directory) / log_name).string();
  const std::string command = "cd " + ShellQuote(directory) + " && " + ShellQuote(gnuplot_command) + " " +
                              ShellQuote(script_name) + " > " + ShellQuote(log_name) + " 2>&1";
  const int raw = std::system(command.c_str());
  if (raw == -1) {
    status.message = "cannot start /bin/sh to run " + gnuplot_command;
    return status;
  }
  if (!WIFEXITED(raw)) {
    status.message = gnuplot_command + " " + script_name + " was killed by signal " + std::to_string(WTERMSIG(raw));
    return status;
  }
  const int code = WEXITSTATUS(raw);
  if (code == 0) {
    status.ok = true;
    std::error_code ignored;
    std::filesystem::remove(status.log_path, ignored);  // an empty log: nothing to read
    status.log_path.clear();
    return status;
  }
  if (code == kShellCommandNotFound || code == kShellCommandNotExecutable) {
    status.message = "gnuplot not found ('" + gnuplot_command +
                     "' cannot be run; install Debian's gnuplot-nox, scripts/install-deps.sh)";
    return status;
  }
  const std::string detail = FirstErrorLine(status.log_path);
  status.message = gnuplot_command + " " + script_name + " failed (exit status " + std::to_string(code) + ")" +
                   (detail.empty() ? std::string() : ": " + detail) + "; see " + status.log_path;
  return status;
}

}  // namespace ldvcal::report
