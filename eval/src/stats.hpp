// Small statistics over samples: mean, standard deviation, median, percentiles.
#pragma once

#include <string>
#include <vector>

namespace siftservo::eval {

struct Summary {
  int n = 0;
  double mean = 0.0, stddev = 0.0, min = 0.0, max = 0.0, median = 0.0, p90 = 0.0, mean_abs = 0.0;
};

/// Summary of the finite values (population standard deviation; linear-interpolated percentiles).
Summary summarize(std::vector<double> values);
double percentile(std::vector<double> values, double p);
/// A table cell: v in the printf format, "-" when not finite.
std::string table_number(double v, const char* format = "%.2f");

}  // namespace siftservo::eval
