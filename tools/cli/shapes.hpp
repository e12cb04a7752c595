// The controller shapes compiled into the host tools. The firmware is built
// for the shape its exported header names; on the host, `adp sil` and
// `adp verify` run every shape the shipped configs use.
#pragma once

#include <stdexcept>
#include <string>
#include <tuple>

#include "adp/adaptation.hpp"
#include "adp/blob_layout.hpp"
#include "adp/params.hpp"
#include "blob_io.hpp"

namespace adp::cli {

using ShippedShapes = std::tuple<Shape<2, 1, 8, 8, 12>,    // the paper's examples
                                 Shape<2, 1, 16, 16, 12>,  // the wide variants
                                 Shape<3, 1, 8, 8, 12>,    // a 3-state plant
                                 Shape<2, 2, 8, 8, 12>>;   // a 2-input plant

inline std::string dims_text(const blob::Dims& d) {
  return "n=" + std::to_string(d.n_states) + " m=" + std::to_string(d.m_inputs) + " action " +
         std::to_string(d.action_hidden) + " critic " + std::to_string(d.critic_hidden) + " model " +
         std::to_string(d.model_hidden) + " table " + std::to_string(d.lut_points);
}

inline bool shipped(const blob::Dims& d);

// Calls f(S{}) for the shipped shape S whose dims are d; throws otherwise.
template <class F, std::size_t I = 0>
void with_shape(const blob::Dims& d, F&& f) {
  if constexpr (I == std::tuple_size_v<ShippedShapes>) {
    throw std::runtime_error("no controller compiled for the shape " + dims_text(d) +
                             " (add it to ShippedShapes in tools/cli/shapes.hpp)");
  } else {
    using S = std::tuple_element_t<I, ShippedShapes>;
    const blob::Dims s = S::dims();
    if (s.n_states == d.n_states && s.m_inputs == d.m_inputs && s.action_hidden == d.action_hidden &&
        s.critic_hidden == d.critic_hidden && s.model_hidden == d.model_hidden && s.lut_points == d.lut_points) {
      f(S{});
      return;
    }
    with_shape<F, I + 1>(d, std::forward<F>(f));
  }
}

// The compiled shapes, for messages: "n=2 m=1 action 8 ...; ...".
template <std::size_t I = 0>
std::string shipped_text() {
  if constexpr (I == std::tuple_size_v<ShippedShapes>) {
    return "";
  } else {
    const std::string rest = shipped_text<I + 1>();
    return dims_text(std::tuple_element_t<I, ShippedShapes>::dims()) + (rest.empty() ? "" : "; " + rest);
  }
}

// Whether a blob asks for the adaptive controller: its Adaptation section's
// flag (adaptation.hpp).
inline bool adaptive(const blobio::Decoded& d) {
  const auto& a = blobio::at(d.sections, blob::Section::Adaptation);
  return !a.empty() && a[kAdaptEnabled] == 1.0f;
}

// Calls f(S{}, A{}) for the shipped shape S of the blob and the adaptation
// A it asks for (NoAdaptation or DeadZoneAdaptation); throws for a shape
// that is not shipped.
template <class F>
void with_build(const blobio::Decoded& d, F&& f) {
  const bool adapt = adaptive(d);
  with_shape(d.dims, [&](auto shape) {
    if (adapt) f(shape, DeadZoneAdaptation{});
    else f(shape, NoAdaptation{});
  });
}

inline bool shipped(const blob::Dims& d) {
  try {
    with_shape(d, [](auto) {});
    return true;
  } catch (const std::runtime_error&) {
    return false;
  }
}

}  // namespace adp::cli
