// The non-template parts of the SIL loop: setup validation, the true stage
// cost and the trajectory CSV.
#include "adp/sim/sil.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include "adp/format.hpp"

namespace adp::sim {

namespace {

// Nine significant digits: enough to tell a bound from its float.
std::string num(double x) { return number_text(x, 9); }

std::string input_name(std::size_t j) { return "input " + std::to_string(j + 1); }

}  // namespace

void validate(const SilSetup& s, int n, int m) {
  const auto mm = static_cast<std::size_t>(m);
  if (s.plant == nullptr) throw std::invalid_argument("SIL setup has no plant");
  if (s.plant->n() != n || s.plant->m() != m)
    throw std::invalid_argument("plant '" + s.plant->name() + "' has " + std::to_string(s.plant->n()) + " states and " +
                                std::to_string(s.plant->m()) + " inputs, the controller " + std::to_string(n) +
                                " and " + std::to_string(m));
  if (s.dead_zones.size() != mm || s.v_min.size() != mm || s.v_max.size() != mm)
    throw std::invalid_argument("SIL setup needs one dead-zone and one command range per input (" + std::to_string(m) +
                                ")");
  if (s.boot_must_succeed && (s.blob == nullptr || s.blob_size == 0))
    throw std::invalid_argument("SIL setup has no parameter blob");
  if (s.x0.size() != n)
    throw std::invalid_argument("initial state has " + std::to_string(s.x0.size()) + " entries, expected " +
                                std::to_string(n));
  if (!s.x0.allFinite()) throw std::invalid_argument("initial state is not finite");
  if (s.steps < 0) throw std::invalid_argument("SIL steps must not be negative");
  if (s.warmup < 0) throw std::invalid_argument("SIL warm-up ticks must not be negative");
  if (s.warmup > 0) {
    if (s.warmup_restart < 0) throw std::invalid_argument("SIL warm-up restart period must not be negative");
    if (s.warmup_start.size() != 0 && (s.warmup_start.size() != n || !s.warmup_start.allFinite()))
      throw std::invalid_argument("SIL warm-up start must be " + std::to_string(n) + " finite numbers");
    const bool draws = s.warmup_restart > 0 || s.warmup_start.size() == 0;
    if (draws && (s.warmup_min.size() != n || s.warmup_max.size() != n || !s.warmup_min.allFinite() ||
                  !s.warmup_max.allFinite() || (s.warmup_min.array() > s.warmup_max.array()).any()))
      throw std::invalid_argument("SIL warm-up box must be " + std::to_string(n) + " finite [min, max] ranges");
  }
  if (s.warmup_ramp < 0 || s.warmup_ramp > s.warmup)
    throw std::invalid_argument("SIL warm-up ramp must lie within the warm-up");
  if (s.warmup_ramp > 0) {
    if (s.warmup_ramp_from.size() != mm) throw std::invalid_argument("SIL warm-up ramp needs one dead-zone per input");
    for (std::size_t j = 0; j < mm; ++j) {
      const DeadZone& d = s.warmup_ramp_from[j];
      if (!(s.v_min[j] <= d.b_l && d.b_r <= s.v_max[j]) || !d.monotone_on(s.v_min[j], s.v_max[j]))
        throw std::invalid_argument(input_name(j) +
                                    ": the warm-up ramp's first dead-zone is not monotone on the "
                                    "command range or its band leaves it");
    }
  }
  if (!(s.gamma > 0.0 && s.gamma <= 1.0)) throw std::invalid_argument("gamma must lie in (0, 1]");
  if (s.Q.rows() != n || s.Q.cols() != n || !s.Q.allFinite())
    throw std::invalid_argument("Q must be a finite " + std::to_string(n) + " x " + std::to_string(n) + " matrix");
  if (s.R.rows() != m || s.R.cols() != m || !s.R.allFinite())
    throw std::invalid_argument("R must be a finite " + std::to_string(m) + " x " + std::to_string(m) + " matrix");
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      if (a != b && s.R(a, b) != 0.0)
        throw std::invalid_argument("R must be diagonal: W_true is one integral per input");
  for (std::size_t j = 0; j < mm; ++j) {
    if (!(s.R(static_cast<int>(j), static_cast<int>(j)) > 0.0))
      throw std::invalid_argument("R must be positive on the diagonal");
    const DeadZone& d = s.dead_zones[j];
    if (!(s.v_min[j] <= d.b_l && d.b_r <= s.v_max[j]))
      throw std::invalid_argument(input_name(j) + ": command range [" + num(s.v_min[j]) + ", " + num(s.v_max[j]) +
                                  "] does not contain the dead band [" + num(d.b_l) + ", " + num(d.b_r) + "]");
    if (!d.monotone_on(s.v_min[j], s.v_max[j]))
      throw std::invalid_argument(input_name(j) + ": the true dead-zone is not monotone on [" + num(s.v_min[j]) + ", " +
                                  num(s.v_max[j]) + "]");
  }
}

void check_command_limits(const SilSetup& s, int j, double lo, double hi) {
  const auto jj = static_cast<std::size_t>(j);
  if (lo < s.v_min[jj] || hi > s.v_max[jj])
    throw std::invalid_argument(input_name(jj) + ": the blob's command limits [" + num(lo) + ", " + num(hi) +
                                "] leave the true dead-zone's monotone range [" + num(s.v_min[jj]) + ", " +
                                num(s.v_max[jj]) + "]");
}

double stage_cost(const SilSetup& s, const Vec& x, const Vec& u) {
  double w = 0.0;
  for (int j = 0; j < u.size(); ++j) {
    const auto jj = static_cast<std::size_t>(j);
    w += s.dead_zones[jj].utility(u(j), s.R(j, j), s.v_min[jj], s.v_max[jj]);
  }
  return x.dot(s.Q * x) + w;
}

std::string trajectory_csv_header(int n, int m, const std::vector<std::string>& extra_names) {
  std::string h = "k";
  for (int i = 1; i <= n; ++i) h += ",x" + std::to_string(i);
  if (m == 1) {
    h += ",v,u";
  } else {
    for (int j = 1; j <= m; ++j) h += ",v" + std::to_string(j);
    for (int j = 1; j <= m; ++j) h += ",u" + std::to_string(j);
  }
  for (const std::string& name : extra_names) h += "," + name;
  return h;
}

std::string trajectory_csv(const Trajectory& t) {
  if (t.extra.size() != t.extra_names.size())
    throw std::invalid_argument("trajectory has " + std::to_string(t.extra_names.size()) + " extra column names and " +
                                std::to_string(t.extra.size()) + " extra columns");
  for (std::size_t c = 0; c < t.extra.size(); ++c)
    if (t.extra[c].size() != t.rows.size())
      throw std::invalid_argument("trajectory column '" + t.extra_names[c] + "' has " +
                                  std::to_string(t.extra[c].size()) + " values for " + std::to_string(t.rows.size()) +
                                  " rows");
  std::string s = trajectory_csv_header(t.n, t.m, t.extra_names) + "\n";
  char buf[32];
  for (std::size_t row = 0; row < t.rows.size(); ++row) {
    const TrajectoryRow& r = t.rows[row];
    if (r.x.size() != t.n || r.v.size() != t.m || r.u.size() != t.m)
      throw std::invalid_argument("trajectory row " + std::to_string(r.k) +
                                  " does not match n = " + std::to_string(t.n) + ", m = " + std::to_string(t.m));
    s += std::to_string(r.k);
    for (const Vec* v : {&r.x, &r.v, &r.u})
      for (Eigen::Index i = 0; i < v->size(); ++i) {
        std::snprintf(buf, sizeof buf, ",%.17g", (*v)(i));
        s += buf;
      }
    for (const std::vector<double>& column : t.extra) {
      std::snprintf(buf, sizeof buf, ",%.17g", column[row]);
      s += buf;
    }
    s += '\n';
  }
  return s;
}

}  // namespace adp::sim
