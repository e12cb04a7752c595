#include "coverage.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "config.hpp"
#include "datalog.hpp"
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
  for (std::size_t k = 0; k < count.size(); ++k) in[k] = count[k] >= min_samples;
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
  if (total > 4e6) throw std::runtime_error("coverage grid of " + std::to_string(cov.cells) + "^" + std::to_string(c.n) +
                                            " cells is too large (identify.coverage_cells)");
  cov.count.assign(static_cast<std::size_t>(total), 0);
  for (Eigen::Index k = 0; k < log.size(); ++k) {
    const Eigen::Index cell = cell_of(cov, log.X.col(k));
    ++cov.samples;
    if (cell < 0)
      ++cov.outside;
    else
      ++cov.count[static_cast<std::size_t>(cell)];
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

Coverage coverage_from_json(const nlohmann::json& j) {
  Coverage cov;
  cov.cells = j.at("cells_per_state").get<int>();
  cov.min_samples = j.at("min_samples").get<int>();
  const auto lo = j.at("box_min").get<std::vector<double>>(), hi = j.at("box_max").get<std::vector<double>>();
  cov.n = static_cast<int>(lo.size());
  cov.lo = Eigen::Map<const Eigen::VectorXd>(lo.data(), static_cast<Eigen::Index>(lo.size()));
  cov.hi = Eigen::Map<const Eigen::VectorXd>(hi.data(), static_cast<Eigen::Index>(hi.size()));
  cov.samples = j.at("samples").get<Eigen::Index>();
  cov.outside = j.at("samples_outside").get<Eigen::Index>();
  cov.count = j.at("counts").get<std::vector<int>>();
  double total = 1;
  for (int i = 0; i < cov.n; ++i) total *= cov.cells;
  if (cov.cells < 1 || hi.size() != lo.size() || static_cast<double>(cov.count.size()) != total)
    throw std::runtime_error("malformed coverage: " + std::to_string(cov.count.size()) + " cell counts for " +
                             std::to_string(cov.cells) + " cells per state and " + std::to_string(cov.n) + " states");
  return cov;
}

}  // namespace adp::cli
