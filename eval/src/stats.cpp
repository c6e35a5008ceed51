#include "stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace siftservo::eval {

double percentile(std::vector<double> v, double p) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p / 100.0 * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

Summary summarize(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  Summary s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  double sum = 0.0, sum_abs = 0.0;
  for (double x : v) {
    sum += x;
    sum_abs += std::abs(x);
  }
  s.mean = sum / s.n;
  s.mean_abs = sum_abs / s.n;
  double sq = 0.0;
  for (double x : v) sq += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(sq / s.n);
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  s.median = percentile(v, 50.0);
  s.p90 = percentile(v, 90.0);
  return s;
}

std::string table_number(double v, const char* format) {
  if (!std::isfinite(v)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

}  // namespace siftservo::eval
