// Compile-time shapes of the controller and the parameters a blob carries.
#pragma once

#include <cstdint>

#include "adp/activation.hpp"
#include "adp/blob_layout.hpp"
#include "adp/config.hpp"
#include "adp/inverse_table.hpp"
#include "adp/mlp.hpp"

namespace adp {

// LutPoints: inverse-table nodes per side of the dead band. 97 keeps the
// linear interpolation's round-trip error Phi(Phi^-1(u)) - u within the 1e-4
// that tests/test_inverse_table.cpp holds it to for the paper's nonlinear
// dead-zone over |u| <= 2; 65 nodes do not (docs/design-choices.md).
template <int N, int M, int ActionHidden, int CriticHidden, int ModelHidden, int LutPoints = 97>
struct Shape {
  static constexpr int n = N;
  static constexpr int m = M;
  static constexpr int action_hidden = ActionHidden;
  static constexpr int critic_hidden = CriticHidden;
  static constexpr int model_hidden = ModelHidden;
  static constexpr int lut_points = LutPoints;
  static constexpr blob::Dims dims() noexcept {
    return blob::Dims{static_cast<std::uint16_t>(N),
                      static_cast<std::uint16_t>(M),
                      static_cast<std::uint16_t>(ActionHidden),
                      static_cast<std::uint16_t>(CriticHidden),
                      static_cast<std::uint16_t>(ModelHidden),
                      static_cast<std::uint16_t>(LutPoints)};
  }
};

// The paper's structures: action 2-8-1, critic 2-8-1, model 3-12-2.
using PaperShape = Shape<2, 1, 8, 8, 12>;

enum MonitorTick : int { kResidualPersist = 0, kFaultClear = 1, kStuckWindow = 2, kTickBudget = 3, kBiasWindow = 4 };
constexpr int kMonitorTickCount = 5;
// The real-time application's settings (app/): the control timer's period,
// one telemetry frame every `decimation` ticks, the serial link's baud rate.
// The controller's tick does not read them.
enum RealTimeSetting : int { kSamplePeriod = 0, kTelemetryDecimation = 1, kLinkBaud = 2 };
constexpr int kRealTimeCount = 3;

template <class S>
struct Params {
  static constexpr int n = S::n, m = S::m;
  using Action = Mlp<n, S::action_hidden, m, act::Tanh, act::Tanh>;
  using Critic = Mlp<n, S::critic_hidden, 1, act::Tanh, act::Logistic>;
  using Model = Mlp<n + m, S::model_hidden, n, act::Tanh, act::Identity>;

  float state_offset[n], state_scale[n];
  float envelope_min[n], envelope_max[n];
  float action_out_offset[m], action_out_scale[m];
  float command_min[m], command_max[m], command_neutral[m];
  float gamma;
  float q[n * n];  // row-major
  float r[m * m];  // row-major
  Action action;
  Critic critic;
  float critic_out_scale;
  float critic_out_offset;
  float model_in_offset[n + m], model_in_scale[n + m];
  Model model;
  float model_out_offset[n], model_out_scale[n];
  InverseTable<S::lut_points> table[m];
  float residual_limit[n], spike_limit[n], bias_limit[n];
  float monitor_ticks[kMonitorTickCount];
  float fault_report_only;          // fault_bit() mask, an integer in a float (see blob_reader.hpp)
  float real_time[kRealTimeCount];  // RealTimeSetting; checked by the application (app/), not the tick

  // Visits every run of floats in blob order: f(section, first, p, count)
  // for the `count` floats at p, which are elements first .. first+count-1
  // of that section (per-input tables share one section). This is the one
  // definition of the payload order; the reader and the writer follow it.
  template <class F>
  ADP_BOOT void for_each_section(F&& f) noexcept {
    using blob::Section;
    auto arr = [&](Section s, float* p, int count, int first = 0) { f(s, first, p, count); };
    arr(Section::StateOffset, state_offset, n);
    arr(Section::StateScale, state_scale, n);
    arr(Section::EnvelopeMin, envelope_min, n);
    arr(Section::EnvelopeMax, envelope_max, n);
    for (int j = 0; j < m; ++j) arr(Section::OutputMin, &table[j].u_min, 1, j);
    for (int j = 0; j < m; ++j) arr(Section::OutputMax, &table[j].u_max, 1, j);
    arr(Section::ActionOutOffset, action_out_offset, m);
    arr(Section::ActionOutScale, action_out_scale, m);
    arr(Section::CommandMin, command_min, m);
    arr(Section::CommandMax, command_max, m);
    arr(Section::CommandNeutral, command_neutral, m);
    arr(Section::Gamma, &gamma, 1);
    arr(Section::Q, q, n * n);
    arr(Section::R, r, m * m);
    arr(Section::ActionW1, action.layer.w, S::action_hidden * n);
    arr(Section::ActionB1, action.layer.b, S::action_hidden);
    arr(Section::ActionW2, action.rest.layer.w, m * S::action_hidden);
    arr(Section::ActionB2, action.rest.layer.b, m);
    arr(Section::CriticW1, critic.layer.w, S::critic_hidden * n);
    arr(Section::CriticB1, critic.layer.b, S::critic_hidden);
    arr(Section::CriticW2, critic.rest.layer.w, S::critic_hidden);
    arr(Section::CriticB2, critic.rest.layer.b, 1);
    arr(Section::CriticOutScale, &critic_out_scale, 1);
    arr(Section::CriticOutOffset, &critic_out_offset, 1);
    arr(Section::ModelInOffset, model_in_offset, n + m);
    arr(Section::ModelInScale, model_in_scale, n + m);
    arr(Section::ModelW1, model.layer.w, S::model_hidden * (n + m));
    arr(Section::ModelB1, model.layer.b, S::model_hidden);
    arr(Section::ModelW2, model.rest.layer.w, n * S::model_hidden);
    arr(Section::ModelB2, model.rest.layer.b, n);
    arr(Section::ModelOutOffset, model_out_offset, n);
    arr(Section::ModelOutScale, model_out_scale, n);
    for (int j = 0; j < m; ++j) arr(Section::LutVPos, table[j].v_pos, S::lut_points, j * S::lut_points);
    for (int j = 0; j < m; ++j) arr(Section::LutVNeg, table[j].v_neg, S::lut_points, j * S::lut_points);
    for (int j = 0; j < m; ++j) arr(Section::LutWPos, table[j].w_pos, S::lut_points, j * S::lut_points);
    for (int j = 0; j < m; ++j) arr(Section::LutWNeg, table[j].w_neg, S::lut_points, j * S::lut_points);
    arr(Section::ResidualLimit, residual_limit, n);
    arr(Section::SpikeLimit, spike_limit, n);
    arr(Section::BiasLimit, bias_limit, n);
    arr(Section::MonitorTicks, monitor_ticks, kMonitorTickCount);
    arr(Section::FaultReportOnly, &fault_report_only, 1);
    arr(Section::RealTime, real_time, kRealTimeCount);
  }

  // The critic's estimate V(x) = scale * (logistic(z) - offset) of the
  // optimal cost from x. The tick does not use it; telemetry and the host
  // tools do.
  float value(const float (&x)[n]) const noexcept {
    float xn[n], z[1];
    for (int i = 0; i < n; ++i) xn[i] = (x[i] - state_offset[i]) * state_scale[i];
    critic.forward(xn, z);
    return critic_out_scale * (z[0] - critic_out_offset);
  }

  // The same order one float at a time: f(section, index in section, float&).
  template <class F>
  void for_each_float(F&& f) noexcept {
    for_each_section([&](blob::Section s, int first, float* p, int count) {
      for (int i = 0; i < count; ++i) f(s, first + i, p[i]);
    });
  }
};

}  // namespace adp
