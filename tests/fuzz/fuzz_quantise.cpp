// Fuzz target: the fixed-point quantiser and networks (fixed_mlp.hpp) on
// arbitrary float networks and input bounds. The input's bytes are the
// floats of an action (2-8-1 tanh), a model (3-12-2 identity output) and a
// critic-shaped (2-8-1 logistic) network, each followed by its input bound,
// then inputs to evaluate. Whatever quantise() accepts must keep every
// accumulator inside int32 (the bound in fixed_mlp.hpp's header): for each
// row the inputs that make its sum largest, +-65535 with the weights' signs,
// give the exact int64 sum, and the outputs are finite and in the
// activation's range for any input, NaN and Inf included. The sanitizers
// (-fno-sanitize-recover=undefined) catch any signed overflow or bad shift.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <limits>

#include "adp/fixed_mlp.hpp"
#include "adp/params.hpp"

namespace {

using Params = adp::Params<adp::PaperShape>;
using Logistic28 = adp::Mlp<2, 8, 1, adp::act::Tanh, adp::act::Logistic>;

struct Reader {
  const std::uint8_t* data;
  std::size_t size, pos = 0;
  float next() {
    std::uint8_t b[4] = {0, 0, 0, 0};
    for (auto& v : b) v = pos < size ? data[pos++] : 0;
    float f;
    std::memcpy(&f, b, sizeof f);
    return f;
  }
};

template <class L>
void check_rows(const L& layer) {
  constexpr int In = L::in, k = L::kProductShift;
  for (int o = 0; o < L::out; ++o) {
    for (int sgn : {1, -1}) {
      std::int32_t x[In];
      std::int64_t exact = layer.b[o];
      for (int i = 0; i < In; ++i) {
        const std::int64_t hi = layer.w_hi[o * In + i], lo = layer.w_lo[o * In + i];
        if (lo < 0 || lo >= 32768) std::abort();
        x[i] = (hi >= 0 ? sgn : -sgn) * adp::fx::kInputLimit;
        exact += ((hi * x[i]) >> k) + ((lo * x[i]) >> (15 + k));
      }
      if (exact > std::numeric_limits<std::int32_t>::max() || exact < std::numeric_limits<std::int32_t>::min())
        std::abort();
      if (layer.accumulate(x, o) != exact) std::abort();
    }
  }
}

template <class Net>
void run(Reader& r, float lo, float hi) {
  static Net net;
  static adp::fx::QuantisedT<Net> q;
  for (auto& v : net.layer.w) v = r.next();
  for (auto& v : net.layer.b) v = r.next();
  for (auto& v : net.rest.layer.w) v = r.next();
  for (auto& v : net.rest.layer.b) v = r.next();
  const float bound = r.next();
  if (!adp::fx::quantise(net, bound, q)) return;
  check_rows(q.hidden);
  check_rows(q.output);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float fixed_inputs[] = {0.0f, bound, -bound, nan, inf, -inf};
  for (int k = 0; k < 8; ++k) {
    float x[Net::in], y[Net::out];
    for (int i = 0; i < Net::in; ++i) x[i] = k < 6 ? fixed_inputs[k] : r.next();
    q.forward(x, y);
    for (float v : y)
      if (!std::isfinite(v) || v < lo || v > hi) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader r{data, size};
  const float big = std::numeric_limits<float>::max();
  run<Params::Action>(r, -1.0f, 1.0f);
  run<Params::Model>(r, -big, big);
  run<Logistic28>(r, 0.0f, 1.0f);
  return 0;
}
