// The fixed-point network backend of the controller, for parts without an
// FPU: Controller<S, Hal, FixedNetworks> runs the action and model networks
// of the tick as quantised copies (fixed_mlp.hpp) made once at init from the
// blob's float networks. Everything else in the tick (normalisation, the
// monitors, the inverse table, the cost) stays float, and the critic, which
// the tick does not use, stays the blob's float network (Params::value()).
//
// Input bounds: the action network sees (x - state_offset) .* state_scale
// for a sanitised state x (inside the envelope, or 0); the model network sees
// the previous sanitised state and the previous predicted output (inside the
// table's [u_min, u_max], or 0) through model_in_offset and model_in_scale.
// load() takes the largest magnitude either can reach, evaluated as the tick
// evaluates it (each map is monotone in x, so the extremes are at the ends),
// as the network's input bound. A blob whose networks cannot be represented
// is refused with blob::Status::NotQuantisable and the controller stays
// disarmed.
#pragma once

#include <cstdint>
#include <type_traits>

#include "adp/blob_layout.hpp"
#include "adp/fixed_mlp.hpp"
#include "adp/params.hpp"

namespace adp {

struct FixedNetworks {
  // Gain: the controller also needs the model's derivative with respect to
  // the actuator outputs (an adaptive controller, adaptation.hpp), taken
  // from the quantised model itself (fx::QuantisedInputGain); the other
  // builds carry none of it.
  template <class S, bool Gain = false>
  class For {
   public:
    static constexpr int n = S::n, m = S::m;
    using Action = fx::QuantisedT<typename Params<S>::Action>;
    using Model = fx::QuantisedT<typename Params<S>::Model>;
    using InputGain = fx::QuantisedInputGain<S::n, S::m, S::n + S::m, S::model_hidden, S::n>;

    blob::Status load(const Params<S>& p) noexcept {
      float action_bound = 0.0f, model_bound = 0.0f;
      for (int i = 0; i < n; ++i) {
        const float ends[3] = {p.envelope_min[i], p.envelope_max[i], 0.0f};
        for (float x : ends) {
          action_bound = larger(action_bound, (x - p.state_offset[i]) * p.state_scale[i]);
          model_bound = larger(model_bound, (x - p.model_in_offset[i]) * p.model_in_scale[i]);
        }
      }
      for (int j = 0; j < m; ++j) {
        const float ends[3] = {p.table[j].u_min, p.table[j].u_max, 0.0f};
        for (float u : ends)
          model_bound = larger(model_bound, (u - p.model_in_offset[n + j]) * p.model_in_scale[n + j]);
      }
      bool ok = fx::quantise(p.action, action_bound, action_) && fx::quantise(p.model, model_bound, model_);
      if constexpr (Gain) ok = ok && gain_.prepare(model_);
      if (!ok) {
        action_ = Action{};
        model_ = Model{};
        return blob::Status::NotQuantisable;
      }
      return blob::Status::Ok;
    }
    void action(const Params<S>&, const float* x, float* y) const noexcept { action_.forward(x, y); }
    void model(const Params<S>&, const float* z, float* y) const noexcept { model_.forward(z, y); }
    void model(const Params<S>&, const float* z, float* y, float* dydu) const noexcept {
      static_assert(Gain, "the model's input gain needs For<S, true>");
      std::int32_t h[S::model_hidden];
      model_.forward(z, h, y);
      gain_.apply(model_, h, dydu);
    }
    const Action& action_network() const noexcept { return action_; }
    const Model& model_network() const noexcept { return model_; }

   private:
    static float larger(float bound, float v) noexcept {
      const float a = v < 0.0f ? -v : v;
      return a > bound ? a : bound;
    }
    struct NoGain {};
    Action action_{};
    Model model_{};
    [[no_unique_address]] std::conditional_t<Gain, InputGain, NoGain> gain_{};
  };
};

}  // namespace adp
