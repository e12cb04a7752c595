// labels: unit
// The fixed-size float32 networks (adp/mlp.hpp) against an independent
// double-precision Eigen reference that uses the exact std:: activations.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include "adp/activation.hpp"
#include "adp/mlp.hpp"
#include "adp/params.hpp"

namespace {

using adp::Dense;
using adp::Mlp;
using adp::Network;
namespace act = adp::act;

// ---- compile-time shapes -------------------------------------------------
using Critic28 = Mlp<2, 8, 1, act::Tanh, act::Logistic>;
using Model312 = Mlp<3, 12, 2, act::Tanh, act::Identity>;
using Action216 = Mlp<2, 16, 1, act::Tanh, act::Tanh>;
using Wide432 = Mlp<4, 32, 3, act::Tanh, act::Identity>;
using Chain = Network<Dense<3, 10, act::Tanh>, Dense<10, 6, act::Logistic>, Dense<6, 2, act::Identity>>;

static_assert(Dense<3, 5, act::Tanh>::in == 3 && Dense<3, 5, act::Tanh>::out == 5, "dense shape");
static_assert(Dense<3, 5, act::Tanh>::weight_count == 5 * 3 + 5, "dense weights + biases");
static_assert(Critic28::in == 2 && Critic28::out == 1 && Critic28::weight_count == 8 * 3 + 1 * 9, "2-8-1");
static_assert(Model312::in == 3 && Model312::out == 2 && Model312::weight_count == 12 * 4 + 2 * 13, "3-12-2");
static_assert(Action216::in == 2 && Action216::out == 1 && Action216::weight_count == 16 * 3 + 1 * 17, "2-16-1");
static_assert(Wide432::in == 4 && Wide432::out == 3 && Wide432::weight_count == 32 * 5 + 3 * 33, "4-32-3");
static_assert(Chain::in == 3 && Chain::out == 2 && Chain::weight_count == 10 * 4 + 6 * 11 + 2 * 7, "3-10-6-2");
static_assert(std::is_same<Chain::Tail::Tail, Network<Dense<6, 2, act::Identity>>>::value, "chain tail");
// Plain storage, nothing hidden: the struct is exactly its weights.
static_assert(sizeof(Critic28) == Critic28::weight_count * sizeof(float), "no padding or hidden state");
static_assert(sizeof(Chain) == Chain::weight_count * sizeof(float), "no padding or hidden state");
static_assert(std::is_trivially_copyable<Chain>::value, "networks are plain data");
static_assert(noexcept(std::declval<const Chain&>().forward(nullptr, nullptr)), "forward is noexcept");
// The paper's networks as the parameter set declares them.
using PaperParams = adp::Params<adp::PaperShape>;
static_assert(PaperParams::Action::in == 2 && PaperParams::Action::out == 1 &&
                  PaperParams::Action::weight_count == 8 * 3 + 1 * 9,
              "action 2-8-1");
static_assert(PaperParams::Critic::in == 2 && PaperParams::Critic::out == 1 &&
                  PaperParams::Critic::weight_count == 8 * 3 + 1 * 9,
              "critic 2-8-1");
static_assert(PaperParams::Model::in == 3 && PaperParams::Model::out == 2 &&
                  PaperParams::Model::weight_count == 12 * 4 + 2 * 13,
              "model 3-12-2");

// ---- the reference -------------------------------------------------------
enum class RefAct { Identity, Tanh, Logistic };
constexpr RefAct ref_act(act::Identity) { return RefAct::Identity; }
constexpr RefAct ref_act(act::Tanh) { return RefAct::Tanh; }
constexpr RefAct ref_act(act::Logistic) { return RefAct::Logistic; }

double apply(RefAct a, double x) {
  switch (a) {
    case RefAct::Identity: return x;
    case RefAct::Tanh: return std::tanh(x);
    case RefAct::Logistic: return 1.0 / (1.0 + std::exp(-x));
  }
  return x;
}

struct RefLayer {
  Eigen::MatrixXd w;
  Eigen::VectorXd b;
  RefAct act;
};

Eigen::VectorXd reference_forward(const std::vector<RefLayer>& layers, Eigen::VectorXd x) {
  for (const auto& l : layers) {
    Eigen::VectorXd z = l.w * x + l.b;
    for (Eigen::Index i = 0; i < z.size(); ++i) z(i) = apply(l.act, z(i));
    x = std::move(z);
  }
  return x;
}

// Fills one dense layer with Glorot-uniform weights (the initialisation the
// trainer uses, so pre-activations stay in the range trained networks see)
// and records the same float values, widened, in the reference.
template <class D>
void fill_layer(D& d, std::mt19937& rng, std::vector<RefLayer>& ref) {
  const double a = std::sqrt(6.0 / (D::in + D::out));
  std::uniform_real_distribution<float> wdist(static_cast<float>(-a), static_cast<float>(a));
  std::uniform_real_distribution<float> bdist(-0.5f, 0.5f);
  RefLayer r{Eigen::MatrixXd(D::out, D::in), Eigen::VectorXd(D::out), ref_act(typename D::activation{})};
  for (int o = 0; o < D::out; ++o) {
    for (int i = 0; i < D::in; ++i) {
      d.w[o * D::in + i] = wdist(rng);
      r.w(o, i) = static_cast<double>(d.w[o * D::in + i]);
    }
    d.b[o] = bdist(rng);
    r.b(o) = static_cast<double>(d.b[o]);
  }
  ref.push_back(std::move(r));
}

template <class L>
void fill(Network<L>& net, std::mt19937& rng, std::vector<RefLayer>& ref) {
  fill_layer(net.layer, rng, ref);
}
template <class L, class Next, class... Rest>
void fill(Network<L, Next, Rest...>& net, std::mt19937& rng, std::vector<RefLayer>& ref) {
  fill_layer(net.layer, rng, ref);
  fill(net.rest, rng, ref);
}

// Max abs error of Net::forward against the reference over `draws` weight
// sets x `inputs` inputs drawn uniformly from [-in_range, in_range].
template <class Net>
double max_forward_error(std::uint32_t seed, int draws, int inputs, float in_range) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xdist(-in_range, in_range);
  double worst = 0.0;
  for (int d = 0; d < draws; ++d) {
    Net net{};
    std::vector<RefLayer> ref;
    fill(net, rng, ref);
    REQUIRE(ref.size() >= 2);
    for (int k = 0; k < inputs; ++k) {
      float x[Net::in];
      Eigen::VectorXd xd(Net::in);
      for (int i = 0; i < Net::in; ++i) {
        x[i] = xdist(rng);
        xd(i) = static_cast<double>(x[i]);
      }
      float y[Net::out];
      net.forward(x, y);
      const Eigen::VectorXd yr = reference_forward(ref, xd);
      for (int o = 0; o < Net::out; ++o) {
        REQUIRE(std::isfinite(y[o]));
        worst = std::max(worst, std::abs(static_cast<double>(y[o]) - yr(o)));
      }
    }
  }
  return worst;
}

constexpr double kTol = 1e-5;

}  // namespace

TEST_CASE("Dense forward is W x + b through the activation, row-major", "[mlp]") {
  // A hand-checkable layer: exact small integers and the identity.
  Dense<3, 2, act::Identity> d{};
  const float w[] = {1, 2, 3, -4, 5, -6};
  for (int i = 0; i < 6; ++i) d.w[i] = w[i];
  d.b[0] = 0.5f;
  d.b[1] = -1.0f;
  const float x[3] = {1.0f, -2.0f, 4.0f};
  float y[2] = {0.0f, 0.0f};
  d.forward(x, y);
  CHECK(y[0] == 1.0f * 1 + 2.0f * -2 + 3.0f * 4 + 0.5f);    // 9.5
  CHECK(y[1] == -4.0f * 1 + 5.0f * -2 + -6.0f * 4 - 1.0f);  // -39
}

TEST_CASE("Network forward matches the double reference", "[mlp]") {
  double e = 0.0;
  SECTION("2-8-1 tanh/logistic (critic)") { e = max_forward_error<Critic28>(11u, 50, 200, 1.5f); }
  SECTION("3-12-2 tanh/identity (model)") { e = max_forward_error<Model312>(12u, 50, 200, 1.5f); }
  SECTION("2-16-1 tanh/tanh (action)") { e = max_forward_error<Action216>(13u, 50, 200, 1.5f); }
  SECTION("4-32-3 tanh/identity") { e = max_forward_error<Wide432>(14u, 30, 200, 1.5f); }
  SECTION("3-10-6-2 tanh/logistic/identity chain") { e = max_forward_error<Chain>(15u, 50, 200, 1.5f); }
  CHECK(e <= kTol);
}

TEST_CASE("Network forward is finite and bounded for extreme inputs", "[mlp]") {
  std::mt19937 rng(21u);
  Critic28 net{};
  std::vector<RefLayer> ref;
  fill(net, rng, ref);
  const float big[] = {1e30f, -1e30f, 1e10f, -1e10f, 1e-40f, 0.0f};
  for (float a : big)
    for (float b : big) {
      const float x[2] = {a, b};
      float y[1] = {-1.0f};
      net.forward(x, y);
      // Logistic output: in [0, 1] whatever the input.
      CHECK(y[0] >= 0.0f);
      CHECK(y[0] <= 1.0f);
    }
}

// With ADP_SIMD, layers of a multiple of four units run four units at a
// time (mlp.hpp). They must equal the scalar loop (b + w x_0 + w x_1 ...,
// then the activation) bit for bit, so host results do not depend on it.
// (Without ADP_SIMD every layer is that loop, and there is nothing to
// compare.)
#ifdef ADP_SIMD
template <class D>
void scalar_forward(const D& d, const float* x, float* y) {
  for (int o = 0; o < D::out; ++o) {
    float s = d.b[o];
    for (int i = 0; i < D::in; ++i) s += d.w[o * D::in + i] * x[i];
    y[o] = D::activation::apply(s);
  }
}

template <class D>
long differences_from_scalar(std::uint32_t seed, long& outputs) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xdist(-3.0f, 3.0f);
  long mismatches = 0;
  for (int draw = 0; draw < 50; ++draw) {
    D d{};
    std::vector<RefLayer> unused;
    fill_layer(d, rng, unused);
    for (int k = 0; k < 200; ++k) {
      float x[D::in], y[D::out], ys[D::out];
      for (auto& v : x) v = xdist(rng);
      d.forward(x, y);
      scalar_forward(d, x, ys);
      for (int o = 0; o < D::out; ++o) {
        std::uint32_t a, b;
        std::memcpy(&a, &y[o], sizeof a);
        std::memcpy(&b, &ys[o], sizeof b);
        mismatches += a != b;
        ++outputs;
      }
    }
  }
  return mismatches;
}

TEST_CASE("Dense: layers of four units (ADP_SIMD) give the scalar loop's result bit for bit", "[mlp]") {
  long outputs = 0, mismatches = 0;
  // The 2-input path (two loads and shuffles) and the general one.
  mismatches += differences_from_scalar<Dense<2, 8, act::Tanh>>(31u, outputs);
  mismatches += differences_from_scalar<Dense<3, 12, act::Tanh>>(32u, outputs);
  mismatches += differences_from_scalar<Dense<4, 32, act::Logistic>>(33u, outputs);
  mismatches += differences_from_scalar<Dense<8, 4, act::Identity>>(34u, outputs);
  INFO(mismatches << " of " << outputs << " outputs differ");
  CHECK(outputs == 50 * 200 * (8 + 12 + 32 + 4));
  CHECK(mismatches == 0);
}
#endif
