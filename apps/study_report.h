// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Small statistics and CSV helpers shared by the studies' reports (micron, cubesat).

#include <string>
#include <vector>

namespace vsfix::apps {

/// Mean; 0 for an empty sample.
double Mean(const std::vector<double>& v);
/// Sample standard deviation (n - 1); 0 for fewer than 2 values.
double Sd(const std::vector<double>& v);
/// Half-width of the 95 % interval of the mean (normal approximation, 1.96 sd / sqrt(n)); 0 for
/// fewer than 2 values.
double Ci95(const std::vector<double>& v);
/// Upper median; 0 for an empty sample.
double Median(std::vector<double> v);
/// CSV text: the header line, then one line per row with round-trip-enough precision (9 digits).
std::string Csv(const std::vector<std::vector<double>>& rows, const std::string& header);

}  // namespace vsfix::apps
