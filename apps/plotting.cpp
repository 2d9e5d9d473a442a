// SPDX-License-Identifier: GPL-2.0-or-later
#include "plotting.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vsfix::apps {

namespace fs = std::filesystem;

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
  const std::string command =
      python + " '" + path.string() + "' '" + dir.string() + "' > '" + log.string() + "' 2>&1";
  const int rc = std::system(command.c_str());
  std::ifstream in(log);
  std::ostringstream text;
  text << in.rdbuf();
  std::string out = text.str();
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  if (rc != 0) {
    const auto last = out.rfind('\n');
    return "plots failed (" + python + " " + path.string() +
           "): " + (last == std::string::npos ? out : out.substr(last + 1));
  }
  return out;
}

}  // namespace vsfix::apps
