// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once
// An X server for a display test: the one DISPLAY names, or an Xvfb of the test's own (Debian
// package xvfb), started as a gtest environment and stopped at the end.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

extern char** environ;  // unistd.h declares it with _GNU_SOURCE only

namespace vsfix::testing {

// An X server for the suite: the one DISPLAY names, or an Xvfb of our own.
class XServer : public ::testing::Environment {
 public:
  void SetUp() override {
    const char* d = std::getenv("DISPLAY");
    if (d != nullptr && *d != '\0') return;
    // Xvfb picks a free display number and writes it to the pipe (-displayfd): two test
    // processes at once get two servers.
    int fds[2];
    if (::pipe(fds) != 0) return;
    // An argument vector, no shell (tests/architecture/check_no_shell.cmake).
    const std::string fd = std::to_string(fds[1]);
    std::vector<std::string> args = {"Xvfb", "-displayfd",   fd,          "-screen",
                                     "0",    "1280x1024x24", "-nolisten", "tcp"};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    if (::posix_spawnp(&pid_, "Xvfb", &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    std::string number;
    pollfd p{fds[0], POLLIN, 0};
    char c = 0;
    while (::poll(&p, 1, 10000) > 0 && ::read(fds[0], &c, 1) == 1 && c != '\n') number += c;
    ::close(fds[0]);
    if (number.empty()) {  // Xvfb missing or refused
      TearDown();
      pid_ = -1;
      return;
    }
    std::string display = ":";
    display += number;
    ::setenv("DISPLAY", display.c_str(), 1);
  }
  void TearDown() override {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }

 private:
  pid_t pid_ = -1;
};

inline const auto* const kXServer = ::testing::AddGlobalTestEnvironment(new XServer);

inline bool HaveDisplay() {
  const char* d = std::getenv("DISPLAY");
  return d != nullptr && *d != '\0';
}

}  // namespace vsfix::testing
