// Running gnuplot: success, a missing program and a failing script give a clear status.

#include "ldvcal/report/gnuplot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace ldvcal::report {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("ldvcal_gnuplot_test_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

bool HaveGnuplot() { return std::system("command -v gnuplot > /dev/null 2>&1") == 0; }

TEST(ShellQuote, SurvivesTheShell) {
  const auto dir = TempDir("quote");
  const std::string tricky = "it's a \"file\" $HOME `x` \\ name";
  const std::string out = (dir / "out.txt").string();
  ASSERT_EQ(std::system(("printf %s " + ShellQuote(tricky) + " > " + ShellQuote(out)).c_str()), 0);
  std::ifstream in(out);
  std::string back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(back, tricky);
  std::filesystem::remove_all(dir);
}

TEST(RunGnuplot, MissingProgramIsReportedNotThrown) {
  const auto dir = TempDir("missing");
  std::ofstream(dir / "a.gp") << "print 1\n";
  const GnuplotStatus s = RunGnuplot("/nonexistent/bin/gnuplot", dir.string(), "a.gp");
  EXPECT_FALSE(s.ok);
  EXPECT_THAT(s.message, StartsWith("gnuplot not found"));
  EXPECT_THAT(s.message, HasSubstr("gnuplot-nox"));
  std::filesystem::remove_all(dir);
}

TEST(RunGnuplot, FailingScriptGivesExitStatusAndTheErrorLine) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  const auto dir = TempDir("failing");
  std::ofstream(dir / "bad.gp") << "set terminal pngcairo\nset output 'x.png'\nplot 'no_such_file.csv' using 1:2\n";
  const GnuplotStatus s = RunGnuplot("gnuplot", dir.string(), "bad.gp");
  EXPECT_FALSE(s.ok);
  EXPECT_THAT(s.message, HasSubstr("failed (exit status"));
  EXPECT_THAT(s.message, HasSubstr("no_such_file.csv"));
  EXPECT_TRUE(std::filesystem::exists(s.log_path));
  std::filesystem::remove_all(dir);
}

TEST(RunGnuplot, RunsInTheGivenDirectory) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  const auto dir = TempDir("ok dir");  // a space in the path on purpose
  std::ofstream(dir / "ok.gp") << "set print 'printed.txt'\nprint 42\n";
  const GnuplotStatus s = RunGnuplot("gnuplot", dir.string(), "ok.gp");
  EXPECT_TRUE(s.ok) << s.message;
  EXPECT_TRUE(s.message.empty());
  std::ifstream printed(dir / "printed.txt");
  int value = 0;
  printed >> value;
  EXPECT_EQ(value, 42);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ldvcal::report
