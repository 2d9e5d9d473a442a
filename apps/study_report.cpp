// SPDX-License-Identifier: GPL-2.0-or-later
#include "study_report.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace vsfix::apps {

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double Sd(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

double Ci95(const std::vector<double>& v) {
  return v.size() < 2 ? 0.0 : 1.96 * Sd(v) / std::sqrt(static_cast<double>(v.size()));
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::string Csv(const std::vector<std::vector<double>>& rows, const std::string& header) {
  std::ostringstream out;
  out << header << "\n" << std::setprecision(9);
  for (const auto& row : rows) {
    for (std::size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << row[i];
    out << "\n";
  }
  return out.str();
}

}  // namespace vsfix::apps
