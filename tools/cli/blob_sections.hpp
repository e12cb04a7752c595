// The blob's sections that come from a config alone, for export and for the
// check that a blob a verb is given still holds what its config exports
// (config_sections, check_config_sections in pipeline.hpp); and the float
// conversions export uses for every section.
#pragma once

#include <Eigen/Dense>
#include <vector>

namespace adp::cli {

struct Config;

// Each entry as a float.
std::vector<float> floats(const Eigen::VectorXd& v);
// Row-major.
std::vector<float> floats(const Eigen::MatrixXd& M);
// Limits rounded to float towards the inside of [lo, hi], so the firmware's
// float limits never leave a range the double config guarantees.
std::vector<float> inward(const Eigen::VectorXd& v, bool lower);
// The Adaptation section's settings (enabled, forgetting, covariance, edge
// ticks), from the config alone.
std::vector<float> adaptation_settings(const Config& c);

}  // namespace adp::cli
