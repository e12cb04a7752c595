#include "coverage.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "config.hpp"
#include "datalog.hpp"
#include "json_in.hpp"
#include "random.hpp"

namespace adp::cli {

namespace {

// The cell of x, or -1 outside the box.
Eigen::Index cell_of(const Coverage& c, const Eigen::VectorXd& x) {
  Eigen::Index idx = 0, stride = 1;
  for (int i = 0; i < c.n; ++i) {
    if (!(x(i) >= c.lo(i) && x(i) <= c.hi(i))) return -1;
    const double f = (x(i) - c.lo(i)) / (c.hi(i) - c.lo(i));
    const int k = std::min(c.cells - 1, static_cast<int>(f * c.cells));
    idx += stride * k;
    stride *= c.cells;
  }
  return idx;
}

}  // namespace

Eigen::Index Coverage::covered_cells() const {
  return static_cast<Eigen::Index>(std::count_if(count.begin(), count.end(), [&](int k) { return k >= min_samples; }));
}

double Coverage::share() const {
  return known() ? static_cast<double>(covered_cells()) / static_cast<double>(total_cells()) : 1.0;
}

bool Coverage::covered(const Eigen::VectorXd& x) const {
  if (!known()) return true;
  const Eigen::Index k = cell_of(*this, x);
  return k >= 0 && count[static_cast<std::size_t>(k)] >= min_samples;
}

std::vector<Eigen::Index> Coverage::grown(int margin) const {
  std::vector<char> in(count.size(), 0);
  for (std::size_t k = 0; k < count.size(); ++k) in[k] = static_cast<char>(count[k] >= min_samples);
  // One cell at a time along each state: a separable dilation by `margin`.
  for (int step = 0; step < margin; ++step) {
    Eigen::Index stride = 1;
    for (int i = 0; i < n; ++i) {
      std::vector<char> next = in;
      for (std::size_t k = 0; k < in.size(); ++k) {
        if (!in[k]) continue;
        const Eigen::Index ki = (static_cast<Eigen::Index>(k) / stride) % cells;
        if (ki > 0) next[k - static_cast<std::size_t>(stride)] = 1;
        if (ki + 1 < cells) next[k + static_cast<std::size_t>(stride)] = 1;
      }
      in.swap(next);
      stride *= cells;
    }
  }
  std::vector<Eigen::Index> out;
  for (std::size_t k = 0; k < in.size(); ++k)
    if (in[k]) out.push_back(static_cast<Eigen::Index>(k));
  return out;
}

Eigen::MatrixXd Coverage::draw(Eigen::Index want, std::uint64_t seed, int margin) const {
  const std::vector<Eigen::Index> cov = grown(margin);
  if (cov.empty()) throw std::runtime_error("the data log covers no cell of the training envelope");
  Uniform rng(seed);
  Eigen::MatrixXd X(n, want);
  const Eigen::VectorXd width = (hi - lo) / cells;
  for (Eigen::Index s = 0; s < want; ++s) {
    Eigen::Index k = cov[std::min(cov.size() - 1, static_cast<std::size_t>(rng() * static_cast<double>(cov.size())))];
    for (int i = 0; i < n; ++i) {
      const Eigen::Index ki = k % cells;
      k /= cells;
      X(i, s) = lo(i) + width(i) * (static_cast<double>(ki) + rng());
    }
  }
  return X;
}

Coverage coverage_of(const Config& c, const DataLog& log) {
  Coverage cov;
  cov.n = c.n;
  cov.lo = c.train_min;
  cov.hi = c.train_max;
  cov.min_samples = c.identify.coverage_min_samples;
  const double N = static_cast<double>(std::max<Eigen::Index>(1, log.size()));
  cov.cells = c.identify.coverage_cells > 0
                  ? c.identify.coverage_cells
                  : std::clamp(static_cast<int>(std::floor(std::pow(N / 10.0, 1.0 / c.n) + 1e-9)), 2, 32);
  double total = 1;
  for (int i = 0; i < c.n; ++i) total *= cov.cells;
  if (total > kMaxCells)
    throw std::runtime_error("coverage grid of " + std::to_string(cov.cells) + "^" + std::to_string(c.n) +
                             " cells is too large (identify.coverage_cells)");
  cov.count.assign(static_cast<std::size_t>(total), 0);
  for (Eigen::Index k = 0; k < log.size(); ++k) {
    const Eigen::Index cell = cell_of(cov, log.X.col(k));
    ++cov.samples;
    if (cell < 0) ++cov.outside;
    else ++cov.count[static_cast<std::size_t>(cell)];
  }
  return cov;
}

nlohmann::json coverage_to_json(const Coverage& cov) {
  return nlohmann::json{{"cells_per_state", cov.cells},
                        {"min_samples", cov.min_samples},
                        {"box_min", std::vector<double>(cov.lo.data(), cov.lo.data() + cov.lo.size())},
                        {"box_max", std::vector<double>(cov.hi.data(), cov.hi.data() + cov.hi.size())},
                        {"samples", cov.samples},
                        {"samples_outside", cov.outside},
                        {"covered_cells", cov.covered_cells()},
                        {"cells", cov.total_cells()},
                        {"share", cov.share()},
                        {"counts", cov.count}};
}

Coverage coverage_from_json(const JsonIn& j, int n) {
  Coverage cov;
  cov.n = n;
  cov.cells = j["cells_per_state"].integer_int(1, kMaxCellsPerState);
  cov.min_samples = j["min_samples"].integer_int(1, 1000000000);
  cov.lo = j["box_min"].vector(n);
  cov.hi = j["box_max"].vector(n);
  if (!(cov.lo.array() < cov.hi.array()).all()) j["box_max"].fail("must lie above box_min in every state");
  cov.samples = j["samples"].integer(0, 1LL << 40);
  cov.outside = j["samples_outside"].integer(0, cov.samples);
  double total = 1;
  for (int i = 0; i < n; ++i) total *= cov.cells;
  if (total > kMaxCells) j["cells_per_state"].fail("gives more than " + std::to_string(kMaxCells) + " cells");
  const JsonIn counts = j["counts"];
  const std::size_t size = counts.size();
  if (static_cast<double>(size) != total)
    counts.fail(std::to_string(size) + " cell counts for " + std::to_string(cov.cells) + " cells per state and " +
                std::to_string(n) + " states");
  cov.count.resize(size);
  for (std::size_t k = 0; k < size; ++k) cov.count[k] = counts[k].integer_int(0, 2000000000);
  return cov;
}

}  // namespace adp::cli
