// labels: unit
// Coverage of the training envelope by a log: cells counted from the
// transitions' starting states, the covered region grown by
// train.coverage_margin cells (the states HDP trains on for a trajectory
// log), draws that stay inside the grown region and fill it, the JSON round
// trip, and the config key (default 1, bounds refused with the key named).
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "config.hpp"
#include "coverage.hpp"
#include "datalog.hpp"
#include "json_in.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using adp::cli::Coverage;

namespace {

// A 2-state grid of `cells` per state over [0, cells]^2 (cell (i, j) is
// [i, i+1] x [j, j+1]) with the given cells covered.
Coverage grid(int cells, const std::vector<std::pair<int, int>>& covered) {
  Coverage c;
  c.n = 2;
  c.cells = cells;
  c.min_samples = 3;
  c.lo = Eigen::Vector2d(0, 0);
  c.hi = Eigen::Vector2d(cells, cells);
  c.count.assign(static_cast<std::size_t>(cells * cells), 1);  // below min_samples: not covered
  for (const auto& [i, j] : covered) c.count[static_cast<std::size_t>(i + cells * j)] = 5;
  return c;
}

std::set<Eigen::Index> as_set(const std::vector<Eigen::Index>& v) { return {v.begin(), v.end()}; }

Eigen::Index at(int cells, int i, int j) { return i + static_cast<Eigen::Index>(cells) * j; }

std::string example1_with_train_line(const std::string& line) {
  std::string text =
      test_support::read_text(fs::path(test_support::env("ADP_SOURCE_DIR")) / "configs" / "example1.toml");
  const std::string from = "samples = 1000\n";
  const auto k = text.find(from);
  REQUIRE(k != std::string::npos);
  text.replace(k, from.size(), from + line + "\n");
  return text;
}

}  // namespace

TEST_CASE("coverage: the covered region grown by a margin of cells") {
  const Coverage c = grid(7, {{3, 3}});
  CHECK(c.covered_cells() == 1);
  CHECK(as_set(c.grown(0)) == std::set<Eigen::Index>{at(7, 3, 3)});
  // Margin 1: the 3x3 block around the cell (a cell within one cell in every state).
  std::set<Eigen::Index> block;
  for (int i = 2; i <= 4; ++i)
    for (int j = 2; j <= 4; ++j) block.insert(at(7, i, j));
  CHECK(as_set(c.grown(1)) == block);
  CHECK(c.grown(2).size() == 25);
  CHECK(c.grown(3).size() == 49);
  CHECK(c.grown(100).size() == 49);  // the grid's edge bounds it

  // At a corner and an edge the margin is cut by the grid, not wrapped
  // around to the far side.
  const Coverage corner = grid(5, {{0, 0}, {4, 2}});
  CHECK(as_set(corner.grown(1)) == std::set<Eigen::Index>{at(5, 0, 0), at(5, 1, 0), at(5, 0, 1), at(5, 1, 1),
                                                          at(5, 3, 1), at(5, 4, 1), at(5, 3, 2), at(5, 4, 2),
                                                          at(5, 3, 3), at(5, 4, 3)});
  // Growing leaves the counts, and so the reported share, as they were.
  CHECK(corner.covered_cells() == 2);
  CHECK(corner.share() == Approx(2.0 / 25.0));
}

TEST_CASE("coverage: draws stay in the grown region, fill it, and are deterministic in the seed") {
  const Coverage c = grid(7, {{3, 3}, {0, 6}});
  for (int margin : {0, 1, 2}) {
    const std::set<Eigen::Index> region = as_set(c.grown(margin));
    const Eigen::MatrixXd X = c.draw(4000, 11, margin);
    REQUIRE(X.rows() == 2);
    REQUIRE(X.cols() == 4000);
    std::set<Eigen::Index> hit;
    for (Eigen::Index s = 0; s < X.cols(); ++s) {
      const int i = static_cast<int>(X(0, s)), j = static_cast<int>(X(1, s));
      INFO("margin " << margin << " state " << X(0, s) << ", " << X(1, s));
      REQUIRE(region.count(at(7, i, j)) == 1);
      hit.insert(at(7, i, j));
    }
    CHECK(hit == region);
    CHECK(c.draw(4000, 11, margin) == X);
    CHECK(c.draw(4000, 12, margin) != X);
  }
  // Margin 0 is the covered cells alone, as before the margin existed.
  CHECK(c.draw(100, 3) == c.draw(100, 3, 0));
  const Coverage none = grid(4, {});
  CHECK_THROWS_WITH(none.draw(10, 1, 2), Catch::Matchers::Contains("covers no cell"));
}

TEST_CASE("coverage: from a log's starting states, and through its JSON") {
  adp::cli::DataLog log;
  log.X.resize(2, 7);
  // Three samples in cell (0, 0) of a 2x2 grid over [-2, 2]^2, two in (1, 1), one outside.
  log.X << -1.5, -1.0, -0.5, 1.0, 1.5, 0.1, 3.0,  //
      -1.5, -1.0, -0.5, 1.0, 1.5, -0.1, 0.0;
  adp::cli::Config cfg;
  cfg.n = 2;
  cfg.train_min = Eigen::Vector2d(-2, -2);
  cfg.train_max = Eigen::Vector2d(2, 2);
  cfg.identify.coverage_cells = 2;
  cfg.identify.coverage_min_samples = 3;
  const Coverage c = adp::cli::coverage_of(cfg, log);
  CHECK(c.samples == 7);
  CHECK(c.outside == 1);
  CHECK(c.count == std::vector<int>{3, 1, 0, 2});
  CHECK(c.covered_cells() == 1);
  CHECK(c.covered(Eigen::Vector2d(-1, -1)));
  CHECK_FALSE(c.covered(Eigen::Vector2d(1, 1)));
  CHECK_FALSE(c.covered(Eigen::Vector2d(3, 0)));
  const nlohmann::json j = adp::cli::coverage_to_json(c);
  const Coverage back = adp::cli::coverage_from_json(adp::cli::JsonIn(j, "identified.json"), 2);
  CHECK(back.count == c.count);
  CHECK(back.cells == c.cells);
  CHECK(back.min_samples == c.min_samples);
  CHECK(as_set(back.grown(1)) == as_set(c.grown(1)));
  // A damaged record is one error naming the file and the key.
  const auto refused = [](nlohmann::json bad, int n, const std::string& says) {
    CHECK_THROWS_WITH(adp::cli::coverage_from_json(adp::cli::JsonIn(bad, "identified.json"), n),
                      Catch::Matchers::Contains("identified.json") && Catch::Matchers::Contains(says));
  };
  nlohmann::json bad = j;
  bad["counts"].push_back(1);
  refused(bad, 2, "5 cell counts for 2 cells per state and 2 states");
  bad = j;
  bad["counts"][0] = -1;
  refused(bad, 2, "counts[0]");
  bad = j;
  bad["box_max"][0] = -3;
  refused(bad, 2, "box_max");
  bad = j;
  bad["cells_per_state"] = 0;
  refused(bad, 2, "cells_per_state");
  refused(j, 3, "box_min");
}

TEST_CASE("coverage: train.coverage_margin in the config") {
  const fs::path dir = fs::temp_directory_path() / ("adp-coverage-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path cfg = dir / "margin.toml";
  CHECK(adp::cli::load_config((fs::path(test_support::env("ADP_SOURCE_DIR")) / "configs" / "example1.toml").string())
            .coverage_margin == 1);
  test_support::write_text(cfg, example1_with_train_line("coverage_margin = 0"));
  CHECK(adp::cli::load_config(cfg.string()).coverage_margin == 0);
  test_support::write_text(cfg, example1_with_train_line("coverage_margin = 3"));
  CHECK(adp::cli::load_config(cfg.string()).coverage_margin == 3);
  test_support::write_text(cfg, example1_with_train_line("coverage_margin = -1"));
  CHECK_THROWS_WITH(adp::cli::load_config(cfg.string()),
                    Catch::Matchers::Contains("'train.coverage_margin' = -1 is outside [0, 1000]"));
  test_support::write_text(cfg, example1_with_train_line("coverage_margin = 1.5"));
  CHECK_THROWS_WITH(adp::cli::load_config(cfg.string()),
                    Catch::Matchers::Contains("'train.coverage_margin' must be an integer"));
  std::error_code ec;
  fs::remove_all(dir, ec);
}
