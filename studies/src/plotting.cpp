// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/plotting.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "vsfix/core/file_io.h"

extern char** environ;

namespace vsfix::studies {

namespace fs = std::filesystem;

namespace {

// Runs `argv` as a child process (no shell: the arguments reach the program as they are, so a
// folder name with quotes or `;` is only a name) with stdout and stderr in `log`. Returns the
// exit status, or -1 with `error` set when it could not be started or ended by a signal.
int Spawn(const std::vector<std::string>& argv, const fs::path& log, std::string& error) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  // Not O_CLOEXEC: this descriptor is the child's stdout.
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    error = std::string("cannot start ") + argv[0] + " (" + std::strerror(rc) + ")";
    return -1;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      error = std::string("waitpid failed (") + std::strerror(errno) + ")";
      return -1;
    }
  }
  if (WIFSIGNALED(status)) {
    error = argv[0] + " ended by signal " + std::to_string(WTERMSIG(status));
    return -1;
  }
  return WEXITSTATUS(status);
}

}  // namespace

std::string RunPlotScript(const std::string& script, const fs::path& dir) {
  const char* env = std::getenv("VSFIX_SCRIPTS_DIR");
  const fs::path scripts = env != nullptr ? fs::path(env) : fs::path(VSFIX_SOURCE_DIR) / "scripts";
  const fs::path path = scripts / script;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return "plots skipped: " + path.string() + " not found";
  // Debian's interpreter, where python3-matplotlib installs (a python3 earlier on PATH may lack
  // it).
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const fs::path log = dir / "plot.log";
  core::CheckOutputPath(log);  // the log is an output too (never over an input)
  std::string error;
  const int rc = Spawn({python, path.string(), dir.string()}, log, error);
  std::ifstream in(log);
  std::ostringstream text;
  text << in.rdbuf();
  std::string out = text.str();
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  if (rc < 0) return "plots failed (" + python + " " + path.string() + "): " + error;
  if (rc != 0) {
    const auto last = out.rfind('\n');
    return "plots failed (" + python + " " + path.string() +
           "): " + (last == std::string::npos ? out : out.substr(last + 1));
  }
  return out;
}

}  // namespace vsfix::studies
