#include "blob_sections.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "adp/fault.hpp"
#include "adp/params.hpp"
#include "blob_io.hpp"
#include "config.hpp"
#include "pipeline.hpp"

namespace adp::cli {

using blob::Section;
using Eigen::MatrixXd;
using Eigen::VectorXd;

std::vector<float> floats(const VectorXd& v) {
  std::vector<float> f(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) f[static_cast<std::size_t>(i)] = static_cast<float>(v(i));
  return f;
}

std::vector<float> inward(const VectorXd& v, bool lower) {
  std::vector<float> f = floats(v);
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double want = v(static_cast<Eigen::Index>(i));
    if (lower && static_cast<double>(f[i]) < want) f[i] = std::nextafter(f[i], std::numeric_limits<float>::infinity());
    if (!lower && static_cast<double>(f[i]) > want)
      f[i] = std::nextafter(f[i], -std::numeric_limits<float>::infinity());
  }
  return f;
}

std::vector<float> floats(const MatrixXd& M) {  // row-major
  std::vector<float> f;
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index k = 0; k < M.cols(); ++k) f.push_back(static_cast<float>(M(r, k)));
  return f;
}

// The Adaptation section's settings, from the config alone.
std::vector<float> adaptation_settings(const Config& c) {
  std::vector<float> a(kAdaptSettingCount);
  a[kAdaptEnabled] = c.adapt ? 1.0f : 0.0f;
  a[kAdaptForgetting] = static_cast<float>(c.adapt_forgetting);
  a[kAdaptCovariance] = static_cast<float>(c.adapt_covariance);
  a[kAdaptEdgeTicks] = static_cast<float>(c.adapt_edge_ticks);
  return a;
}

blobio::Sections config_sections(const Config& c) {
  blobio::Sections s;
  auto set = [&](Section id, std::vector<float> v) { blobio::at(s, id) = std::move(v); };
  set(Section::EnvelopeMin, floats(c.fault_min));
  set(Section::EnvelopeMax, floats(c.fault_max));
  set(Section::CommandMin, inward(c.command_min, true));
  set(Section::CommandMax, inward(c.command_max, false));
  set(Section::Gamma, {static_cast<float>(c.gamma)});
  set(Section::Q, floats(c.Q));
  set(Section::R, floats(c.R));
  set(Section::MonitorTicks,
      {static_cast<float>(c.residual_persist), static_cast<float>(c.fault_clear), static_cast<float>(c.stuck_window),
       static_cast<float>(c.tick_budget), static_cast<float>(c.bias_window)});
  std::uint32_t report_only = 0;
  for (const std::string& f : c.report_only)
    report_only |= fault_bit(f == "model_residual"  ? FaultCode::ModelResidual
                             : f == "deadline_miss" ? FaultCode::DeadlineMiss
                                                    : FaultCode::AdaptationLimit);
  set(Section::FaultReportOnly, {static_cast<float>(report_only)});
  std::vector<float> real_time(kRealTimeCount);
  real_time[kSamplePeriod] = static_cast<float>(c.sample_period);
  real_time[kTelemetryDecimation] = static_cast<float>(c.telemetry_decimation);
  real_time[kLinkBaud] = static_cast<float>(c.link_baud);
  set(Section::RealTime, real_time);
  return s;
}

void check_config_sections(const blobio::Decoded& d, const std::string& file, const Config& c) {
  const blobio::Sections want = config_sections(c);
  for (int k = 0; k < static_cast<int>(Section::Count); ++k) {
    const auto id = static_cast<Section>(k);
    const std::vector<float>& w = blobio::at(want, id);
    // The real-time settings are not in the settings hash (a config may
    // change its [run] sample_period or [link] after export).
    if (w.empty() || id == Section::RealTime) continue;
    const std::vector<float>& got = blobio::at(d.sections, id);
    if (got != w)
      throw std::runtime_error(file + ": its " + blobio::section_name(id) + " differs from what config '" + c.name +
                               "' exports, though its settings hash matches: edited after export? Export it again, "
                               "or pass --force to use it as it is");
  }
  // The Adaptation section's settings (not its ranges, which come from the identification).
  const std::vector<float>& a = blobio::at(d.sections, Section::Adaptation);
  const std::vector<float> mine = adaptation_settings(c);
  if (a.size() < mine.size() || !std::equal(mine.begin(), mine.end(), a.begin()))
    throw std::runtime_error(file + ": its adaptation settings differ from what config '" + c.name +
                             "' exports, though its settings hash matches: edited after export? Export it again, or "
                             "pass --force to use it as it is");
}

}  // namespace adp::cli
