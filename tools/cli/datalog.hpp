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
// number, at least `min_rows` rows. Errors name the file and line.
DataLog read_datalog(const std::string& path, int n, int m, int min_rows);
void write_datalog(const std::string& path, const DataLog& log);

// Writes via a temporary file and a rename, so a failed write leaves nothing.
void write_text_atomic(const std::string& path, const std::string& text);

}  // namespace adp::cli
