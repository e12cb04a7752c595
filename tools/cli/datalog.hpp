// The input/output data log: one row per transition, header
//   x1..xn, v1..vm, u1..um, x1_next..xn_next
// (commands v, actuator outputs u). A real plant's logger writes the same
// format; everything downstream of `collect` reads only this.
#pragma once

#include <Eigen/Dense>
#include <string>

namespace adp::cli {

struct DataLog {
  int n = 0, m = 0;
  Eigen::MatrixXd X, V, U, Xnext;  // columns are samples
  Eigen::Index size() const { return X.cols(); }
};

std::string datalog_header(int n, int m);

// Strict reader: header must match the dimensions, every field a finite
// number, at least `min_rows` rows. Lines starting with '#' (the provenance
// line adp writes first) are skipped. Errors name the file and line.
DataLog read_datalog(const std::string& path, int n, int m, int min_rows);

// The log as CSV text: `comment` (a '#' line, see provenance.hpp) first,
// then the header and one row per transition at full precision.
std::string datalog_csv(const DataLog& log, const std::string& comment);

// At most max_rows transitions of log, evenly spaced (row floor(i N / K)),
// all of them when it has no more.
DataLog subsample(const DataLog& log, Eigen::Index max_rows);

}  // namespace adp::cli
