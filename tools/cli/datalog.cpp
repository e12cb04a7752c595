#include "datalog.hpp"

#include "text.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace adp::cli {

std::string datalog_header(int n, int m) {
  std::string h;
  auto add = [&](const std::string& s) { h += (h.empty() ? "" : ",") + s; };
  for (int i = 1; i <= n; ++i) add("x" + std::to_string(i));
  for (int j = 1; j <= m; ++j) add("v" + std::to_string(j));
  for (int j = 1; j <= m; ++j) add("u" + std::to_string(j));
  for (int i = 1; i <= n; ++i) add("x" + std::to_string(i) + "_next");
  return h;
}

DataLog read_datalog(const std::string& path, int n, int m, int min_rows) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open data log");
  const int cols = 2 * n + 2 * m;
  std::string line;
  int lineno = 0;
  do {
    if (!std::getline(in, line)) throw std::runtime_error(path + ":" + std::to_string(lineno + 1) + ": empty data log");
    ++lineno;
  } while (!line.empty() && line[0] == '#');
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::string want = datalog_header(n, m);
  if (line != want)
    throw std::runtime_error(path + ":" + std::to_string(lineno) + ": header is '" + printable(line) + "', expected '" +
                             want + "'");
  std::vector<double> vals;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    int count = 0;
    const char* p = line.c_str();
    while (true) {
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(p, &end);
      if (end == p || errno == ERANGE || !std::isfinite(v))
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": field " + std::to_string(count + 1) +
                                 " is not a finite number");
      vals.push_back(v);
      ++count;
      while (*end == ' ' || *end == '\t') ++end;
      if (*end == '\0') break;
      if (*end != ',')
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": field " + std::to_string(count) +
                                 " is not a finite number");
      p = end + 1;
    }
    if (count != cols)
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + std::to_string(count) +
                               " columns, expected " + std::to_string(cols));
  }
  const Eigen::Index rows = static_cast<Eigen::Index>(vals.size() / static_cast<std::size_t>(cols));
  if (rows < min_rows)
    throw std::runtime_error(path + ": " + std::to_string(rows) + " data rows, at least " + std::to_string(min_rows) +
                             " needed");
  Eigen::Map<Eigen::MatrixXd> all(vals.data(), cols, rows);
  DataLog log;
  log.n = n;
  log.m = m;
  log.X = all.topRows(n);
  log.V = all.middleRows(n, m);
  log.U = all.middleRows(n + m, m);
  log.Xnext = all.bottomRows(n);
  return log;
}

std::string datalog_csv(const DataLog& log, const std::string& comment) {
  std::string s = comment + datalog_header(log.n, log.m) + "\n";
  s.reserve(s.size() + static_cast<std::size_t>(log.size()) * static_cast<std::size_t>(2 * (log.n + log.m)) * 24);
  char buf[40];
  for (Eigen::Index k = 0; k < log.size(); ++k) {
    bool first = true;
    auto put = [&](double v) {
      std::snprintf(buf, sizeof buf, "%s%.17g", first ? "" : ",", v);
      s += buf;
      first = false;
    };
    for (int i = 0; i < log.n; ++i) put(log.X(i, k));
    for (int j = 0; j < log.m; ++j) put(log.V(j, k));
    for (int j = 0; j < log.m; ++j) put(log.U(j, k));
    for (int i = 0; i < log.n; ++i) put(log.Xnext(i, k));
    s += "\n";
  }
  return s;
}

DataLog subsample(const DataLog& log, Eigen::Index max_rows) {
  const Eigen::Index N = log.size();
  if (max_rows <= 0 || N <= max_rows) return log;
  DataLog out;
  out.n = log.n;
  out.m = log.m;
  out.X.resize(log.n, max_rows);
  out.V.resize(log.m, max_rows);
  out.U.resize(log.m, max_rows);
  out.Xnext.resize(log.n, max_rows);
  for (Eigen::Index i = 0; i < max_rows; ++i) {
    const Eigen::Index k = i * N / max_rows;
    out.X.col(i) = log.X.col(k);
    out.V.col(i) = log.V.col(k);
    out.U.col(i) = log.U.col(k);
    out.Xnext.col(i) = log.Xnext.col(k);
  }
  return out;
}

}  // namespace adp::cli
