// Where the data runs out: a grid of cells over the training envelope, a
// cell covered when at least min_samples transitions start in it. HDP trains
// on states of the covered cells, and verify marks the states outside them.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

namespace adp::cli {

struct Config;
struct DataLog;
class JsonIn;

// Bounds of the grid: identify.coverage_cells per state, and cells in all.
inline constexpr int kMaxCellsPerState = 1000;
inline constexpr double kMaxCells = 4e6;

struct Coverage {
  int n = 0;
  int cells = 0;  // per state; 0: no coverage known (every state counts as covered)
  int min_samples = 0;
  Eigen::VectorXd lo, hi;    // the grid's box (the training envelope)
  std::vector<int> count;    // per cell, state 0 the fastest index
  Eigen::Index samples = 0;  // transitions counted
  Eigen::Index outside = 0;  // of them, starting outside the box

  bool known() const { return cells > 0; }
  Eigen::Index total_cells() const { return static_cast<Eigen::Index>(count.size()); }
  Eigen::Index covered_cells() const;
  double share() const;  // covered cells / cells (1 when unknown)
  // x in the box and its cell covered (true when unknown).
  bool covered(const Eigen::VectorXd& x) const;
  // `count` states uniform over the covered region grown by `margin` cells
  // (any cell within margin cells of a covered one, in every state): a cell
  // drawn uniformly, then a point uniform in it. Deterministic in the seed.
  Eigen::MatrixXd draw(Eigen::Index count, std::uint64_t seed, int margin = 0) const;
  // Cells within margin cells of a covered cell.
  std::vector<Eigen::Index> grown(int margin) const;
};

// From the transitions' starting states; cells per state from the config
// (identify.coverage_cells), else floor((N / 10)^(1/n)) within [2, 32]: an
// ideal log then has about ten samples a cell.
Coverage coverage_of(const Config& c, const DataLog& log);

nlohmann::json coverage_to_json(const Coverage& cov);
// Checked (json_in.hpp) against n states: a damaged record is one error
// naming the file and the key.
Coverage coverage_from_json(const JsonIn& j, int n);

}  // namespace adp::cli
