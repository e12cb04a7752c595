// The whole firmware in one include. What each header provides:
//
//   adp/config.hpp          build macros (ADP_SIMD, ADP_ARM_FP_ASM, ADP_UNROLL)
//   adp/branchless.hpp      select, the clamps, float_bits, is_finite
//   adp/activation.hpp      fast_tanh and the activation policies (act::Tanh, Logistic, Identity)
//   adp/mlp.hpp             Mlp<In, Hidden, Out, HiddenAct, OutAct>: fixed-size float networks
//   adp/inverse_table.hpp   InverseTable<L>: the dead-zone inverse u -> v and W(u)
//   adp/blob_layout.hpp     the parameter blob's format: header, sections, Status
//   adp/params.hpp          Shape<...> and Params<S>: what a blob carries, in blob order
//   adp/blob_reader.hpp     blob::load: validate a blob into Params<S>
//   adp/fault.hpp           FaultCode and the latched FaultManager
//   adp/telemetry.hpp       Telemetry<n, m>: one record per tick (AdaptiveTelemetry: with the estimates)
//   adp/adaptation.hpp      DeadZoneAdaptation: the online dead-zone estimator, the blob's Adaptation section
//   adp/fixed_mlp.hpp       fx::QuantisedMlp: integer networks for parts without an FPU
//   adp/fixed_networks.hpp  FixedNetworks: the controller's integer network backend
//   adp/controller.hpp      Controller<S, Hal, Nets, Adapt>: init(blob), tick()
#pragma once

#include "adp/activation.hpp"
#include "adp/adaptation.hpp"
#include "adp/blob_layout.hpp"
#include "adp/blob_reader.hpp"
#include "adp/branchless.hpp"
#include "adp/config.hpp"
#include "adp/controller.hpp"
#include "adp/fault.hpp"
#include "adp/fixed_mlp.hpp"
#include "adp/fixed_networks.hpp"
#include "adp/inverse_table.hpp"
#include "adp/mlp.hpp"
#include "adp/params.hpp"
#include "adp/telemetry.hpp"
