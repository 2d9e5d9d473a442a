// SPDX-License-Identifier: GPL-2.0-or-later
// The plotting scripts run as a child process with an argument vector: an output folder whose name
// holds shell syntax is passed through as a name and never run.
#include "vsfix/studies/plotting.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class PlotScriptTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest runs the cases of this file as parallel processes, and a shared
    // folder that each SetUp empties made them fail each other.
    root_ = fs::path(VSFIX_TEST_TMP) /
            (std::string("plotting_") +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_ / "scripts");
    // A stand-in plotting script: writes the folder it was given into that folder, prints a line.
    std::ofstream(root_ / "scripts" / "probe.py")
        << "import sys, os\n"
        << "open(os.path.join(sys.argv[1], 'seen.txt'), 'w').write(sys.argv[1])\n"
        << "print('plots: probe done')\n";
    std::ofstream(root_ / "scripts" / "fails.py") << "import sys\nprint('no matplotlib')\n"
                                                  << "sys.exit(3)\n";
    ::setenv("VSFIX_SCRIPTS_DIR", (root_ / "scripts").c_str(), 1);
  }
  void TearDown() override { ::unsetenv("VSFIX_SCRIPTS_DIR"); }
  fs::path root_;
};

TEST_F(PlotScriptTest, FolderNameWithShellSyntaxIsOnlyAName) {
  const fs::path pwned = root_ / "pwned";
  for (const std::string& name : {std::string("a'; touch '") + pwned.string() + "'; '",
                                  std::string("b\"$(touch ") + pwned.string() + ")\"",
                                  std::string("c`touch ") + pwned.string() + "` ; & | > <"}) {
    const fs::path dir = root_ / name;
    fs::create_directories(dir);
    const std::string status = RunPlotScript("probe.py", dir);
    EXPECT_EQ(status, "plots: probe done") << name;
    EXPECT_EQ(Slurp(dir / "seen.txt"), dir.string()) << "the script got another argument";
    EXPECT_FALSE(fs::exists(pwned)) << "a folder name ran as shell: " << name;
  }
}

TEST_F(PlotScriptTest, ScriptFailureIsReportedWithItsLastLine) {
  const fs::path dir = root_ / "out";
  fs::create_directories(dir);
  const std::string status = RunPlotScript("fails.py", dir);
  EXPECT_NE(status.find("plots failed"), std::string::npos) << status;
  EXPECT_NE(status.find("no matplotlib"), std::string::npos) << status;
}

TEST_F(PlotScriptTest, MissingScriptIsSkippedWithItsPath) {
  const std::string status = RunPlotScript("absent.py", root_);
  EXPECT_NE(status.find("plots skipped"), std::string::npos) << status;
  EXPECT_NE(status.find("absent.py"), std::string::npos) << status;
}

}  // namespace
}  // namespace vsfix::studies
