// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once
// What the display tests share: an X server (the one DISPLAY names, or an Xvfb of the test's own,
// Debian package xvfb, started as a gtest environment and stopped at the end), the message a
// window gives without one, and the pixel checks on a grabbed window.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "vsfix/core/error.h"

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

/// The core::InputError `open` (a window's constructor) throws with DISPLAY unset ("" if none).
inline std::string MessageWithoutDisplay(const std::function<void()>& open) {
  const std::string saved = HaveDisplay() ? std::getenv("DISPLAY") : "";
  ::unsetenv("DISPLAY");
  std::string message;
  try {
    open();
  } catch (const core::InputError& e) {
    message = e.what();
  }
  if (!saved.empty()) ::setenv("DISPLAY", saved.c_str(), 1);
  return message;
}

inline cv::Vec3b Bgr(unsigned char r, unsigned char g, unsigned char b) {
  return cv::Vec3b(b, g, r);
}

/// Whether a pixel of `colour` lies within `radius_px` (a square) of `p` in `shot` (BGR).
inline bool ColourNear(const cv::Mat& shot, const Eigen::Vector2d& p, cv::Vec3b colour,
                       int radius_px) {
  for (int dv = -radius_px; dv <= radius_px; ++dv) {
    for (int du = -radius_px; du <= radius_px; ++du) {
      const int u = static_cast<int>(std::lround(p.x())) + du;
      const int v = static_cast<int>(std::lround(p.y())) + dv;
      if (u < 0 || v < 0 || u >= shot.cols || v >= shot.rows) continue;
      if (shot.at<cv::Vec3b>(v, u) == colour) return true;
    }
  }
  return false;
}

}  // namespace vsfix::testing
