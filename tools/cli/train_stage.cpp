// train: iterative HDP on the identified model over the log's own states.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "artifacts.hpp"
#include "resources.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

hdp::Options hdp_options(const Config& c) {
  hdp::Options o;
  o.gamma = c.gamma;
  o.Q = c.Q;
  o.r_diag = c.R.diagonal();
  o.n_star = c.n_star;
  o.critic_hidden = c.critic_hidden;
  o.action_hidden = c.action_hidden;
  o.optimizer = c.train_optimizer;
  o.critic_learning_rate = c.critic_learning_rate;
  o.action_learning_rate = c.action_learning_rate;
  o.iterations = c.iterations;
  o.until_converged = c.until_converged;
  o.max_iterations = c.max_iterations;
  o.critic_weight_floor = c.critic_weight_floor;
  o.seed = c.seed + 40;
  o.state_offset = 0.5 * (c.train_min + c.train_max);
  o.state_scale = (2.0 * VectorXd::Ones(c.n)).cwiseQuotient(c.train_max - c.train_min);
  return o;
}

hdp::Result train_stage(const Config& c, const IdentifyResult& id, const DataLog& log,
                        const std::function<void()>& before_training) {
  const Eigen::Index holdout = train_holdout_rows(c.train_samples);
  refuse_degenerate(log);
  bool independent = true;
  for (std::size_t k = 1; k < log.run.size() && independent; ++k) independent = log.run[k] != log.run[k - 1];
  MatrixXd train, hold;
  if (independent) {
    if (log.size() < c.train_samples + holdout)
      throw std::runtime_error("data log has " + std::to_string(log.size()) + " rows; training needs " +
                               std::to_string(c.train_samples + holdout) + " (train.samples plus a fifth held out)");
    // The log's rows are independent draws: the first rows train, the last are held out.
    train = log.X.leftCols(c.train_samples);
    hold = log.X.rightCols(holdout);
  } else {
    // Trajectories: their states crowd where the runs went. The states the
    // data supports, evenly: uniform over the covered cells and a margin of
    // train.coverage_margin cells around them (the model's smooth reach).
    if (!id.coverage.known())
      throw std::runtime_error("the identification has no coverage of the log (identify again with this version)");
    train = id.coverage.draw(c.train_samples, c.seed + 50, c.coverage_margin);
    hold = id.coverage.draw(holdout, c.seed + 51, c.coverage_margin);
  }
  if (before_training) before_training();
  Progress progress("train");
  hdp::Options o = hdp_options(c);
  o.on_iteration = [&](int i, int limit) { progress.update(fmt::format("HDP iteration {}/{}", i, limit)); };
  return hdp::train(hdp_problem(id.identification), o, train, hold, c.x0);
}

}  // namespace adp::cli
