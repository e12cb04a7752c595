// labels: unit
// The parameter blob: layout, the firmware reader and validator
// (adp/blob_layout.hpp, adp/blob_reader.hpp), and the host writer. Every
// corruption a flash image can suffer is refused, with the right reason.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <set>
#include <vector>

#include "adp/blob_layout.hpp"
#include "adp/blob_reader.hpp"
#include "adp/params.hpp"
#include "adp/sim/plant.hpp"
#include "blob_io.hpp"
#include "support/reference_params.hpp"

namespace {

using adp::PaperShape;
using adp::Params;
using adp::Shape;
using adp::blob::Section;
using adp::blob::Status;
using Bytes = std::vector<std::uint8_t>;

using WideShape = Shape<2, 1, 16, 16, 12>;
using MultiShape = Shape<3, 2, 6, 5, 7, 9>;  // m = 2, n = 3
using OddShape = Shape<4, 3, 5, 11, 3, 17>;

template <class S>
Params<S> valid_params(std::uint32_t seed = 7u) {
  return adp::test::reference_params<S>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, seed);
}

template <class S>
Bytes blob_of(const Params<S>& p) {
  return adp::blobio::write(S::dims(), adp::blobio::sections_of(p));
}

template <class S>
Status load(const Bytes& b) {
  static Params<S> out;  // static: keeps the loop below free of large stack frames
  out = Params<S>{};
  return adp::blob::load(b.data(), b.size(), out);
}

// As the adaptive controller loads a blob: the parameters, then the
// Adaptation section against them.
template <class S>
Status load_adaptive(const Bytes& b) {
  static Params<S> out;
  static adp::AdaptationSettings<S::m> a;
  out = Params<S>{};
  a = adp::AdaptationSettings<S::m>{};
  const Status s = adp::blob::load(b.data(), b.size(), out);
  return s == Status::Ok ? adp::blob::load_adaptation(b.data(), b.size(), out, a) : s;
}

// Adaptation on, gains in [0.5, 1.5], each breakpoint free to move by half
// of itself (the exporter's defaults).
template <class S>
adp::AdaptationSettings<S::m> adaptation_on(const Params<S>& p) {
  auto a = adp::adaptation_off<S::m>();
  a.setting(adp::kAdaptEnabled) = 1.0f;
  for (int j = 0; j < S::m; ++j) {
    const float b[2] = {p.table[j].v_neg[0], p.table[j].v_pos[0]};
    for (int s = 0; s < 2; ++s) {
      a.range(j)[adp::kGainMin + 2 * s] = 0.5f;
      a.range(j)[adp::kGainMax + 2 * s] = 1.5f;
      a.range(j)[adp::kShiftMin + 2 * s] = -0.5f * std::abs(b[s]);
      a.range(j)[adp::kShiftMax + 2 * s] = 0.5f * std::abs(b[s]);
    }
  }
  return a;
}

void put_u32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b[at + k] = static_cast<std::uint8_t>(v >> (8 * k));
}

void reseal(Bytes& b) { put_u32(b, b.size() - 4, adp::blob::crc32(b.data(), b.size() - 4)); }

// Offset in the blob of float `index` of section `s`.
std::size_t float_offset(const adp::blob::Dims& d, Section s, std::size_t index) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(s); ++i)
    k += adp::blob::section_size(static_cast<Section>(i), d);
  return adp::blob::kHeaderBytes + 4 * (k + index);
}

// The reason class a single flipped bit at `byte` must produce.
Status expected_for_flip(std::size_t byte) {
  if (byte < 4) return Status::BadMagic;
  if (byte < 6) return Status::BadVersion;
  if (byte < 8) return Status::BadHeaderSize;
  if (byte < 24) return Status::BadLength;  // total_bytes, or dims whose size no longer matches
  return Status::BadCrc;                    // payload or the CRC itself
}

template <class S>
void check_visit_order() {
  Params<S> p{};
  const auto d = S::dims();
  std::vector<Section> order;
  std::vector<int> index;
  std::set<const float*> seen;
  p.for_each_float([&](Section s, int i, float& f) {
    order.push_back(s);
    index.push_back(i);
    seen.insert(&f);
  });
  // Every section but the last, Adaptation, which the adaptive controller
  // reads into its own AdaptationSettings (adaptation.hpp).
  const std::size_t adaptation = adp::blob::section_size(Section::Adaptation, d);
  static_assert(static_cast<std::size_t>(Section::Adaptation) + 1 == adp::blob::kSectionCount,
                "Adaptation is the last section");
  CHECK(adaptation == static_cast<std::size_t>(adp::AdaptationSettings<S::m>::floats));
  CHECK(sizeof(adp::AdaptationSettings<S::m>) == adaptation * sizeof(float));
  REQUIRE(order.size() + adaptation == adp::blob::payload_floats(d));
  CHECK(adp::blob::section_offset(Section::Adaptation, d) == adp::blob::kHeaderBytes + 4 * order.size());
  // Every float visited once; only the per-input copy of R_jj in each
  // table (r_diag) is not in the blob, so nothing else is left out.
  CHECK(seen.size() == order.size());
  CHECK(sizeof(Params<S>) == (order.size() + S::m) * sizeof(float));
  // Section-major in enum order, each section section_size() long, indices
  // 0, 1, ... within it.
  std::size_t k = 0;
  for (std::size_t s = 0; s + 1 < adp::blob::kSectionCount; ++s) {
    const auto id = static_cast<Section>(s);
    const std::size_t count = adp::blob::section_size(id, d);
    INFO("section " << adp::blobio::section_name(id));
    for (std::size_t i = 0; i < count; ++i, ++k) {
      REQUIRE(order[k] == id);
      REQUIRE(index[k] == static_cast<int>(i));
    }
  }
  CHECK(k == order.size());
  // The networks' floats are their sections.
  CHECK(adp::blob::section_size(Section::ActionW1, d) + adp::blob::section_size(Section::ActionB1, d) +
            adp::blob::section_size(Section::ActionW2, d) + adp::blob::section_size(Section::ActionB2, d) ==
        Params<S>::Action::weight_count);
  CHECK(adp::blob::section_size(Section::CriticW1, d) + adp::blob::section_size(Section::CriticB1, d) +
            adp::blob::section_size(Section::CriticW2, d) + adp::blob::section_size(Section::CriticB2, d) ==
        Params<S>::Critic::weight_count);
  CHECK(adp::blob::section_size(Section::ModelW1, d) + adp::blob::section_size(Section::ModelB1, d) +
            adp::blob::section_size(Section::ModelW2, d) + adp::blob::section_size(Section::ModelB2, d) ==
        Params<S>::Model::weight_count);
}

template <class S>
void check_round_trip(std::uint32_t seed) {
  const Params<S> p = valid_params<S>(seed);
  const Bytes b = blob_of(p);
  REQUIRE(b.size() == adp::blob::total_bytes(S::dims()));
  Params<S> q{};
  REQUIRE(adp::blob::load(b.data(), b.size(), q) == Status::Ok);
  // Bit-identical sections.
  const auto a = adp::blobio::sections_of(p), c = adp::blobio::sections_of(q);
  for (std::size_t s = 0; s < adp::blob::kSectionCount; ++s) {
    INFO("section " << adp::blobio::section_name(static_cast<Section>(s)));
    REQUIRE(a[s].size() == adp::blob::section_size(static_cast<Section>(s), S::dims()));
    REQUIRE(c[s].size() == a[s].size());
    CHECK(std::memcmp(a[s].data(), c[s].data(), a[s].size() * sizeof(float)) == 0);
  }
  for (int j = 0; j < S::m; ++j) CHECK(q.table[j].r_diag == p.r[j * S::m + j]);
  // The host decoder agrees.
  const auto dec = adp::blobio::read(b);
  CHECK(adp::blob::same_dims(dec.dims, S::dims()));
  for (std::size_t s = 0; s < adp::blob::kSectionCount; ++s) CHECK(dec.sections[s] == a[s]);
  // Writing the loaded parameters reproduces the blob byte for byte.
  CHECK(blob_of(q) == b);
}

}  // namespace

TEST_CASE("CRC-32 is the IEEE 802.3 one", "[blob]") {
  const char* check = "123456789";
  CHECK(adp::blob::crc32(reinterpret_cast<const std::uint8_t*>(check), 9) == 0xCBF43926u);
  CHECK(adp::blob::crc32(nullptr, 0) == 0u);
}

TEST_CASE("Params::for_each_float visits the sections in blob order", "[blob]") {
  check_visit_order<PaperShape>();
  check_visit_order<WideShape>();
  check_visit_order<MultiShape>();
  check_visit_order<OddShape>();
}

TEST_CASE("A valid blob loads and round-trips every section", "[blob]") {
  check_round_trip<PaperShape>(1u);
  check_round_trip<WideShape>(2u);
  check_round_trip<MultiShape>(3u);
  check_round_trip<OddShape>(4u);
}

TEST_CASE("Every single-bit flip is refused with its reason", "[blob]") {
  const Bytes good = blob_of(valid_params<PaperShape>());
  REQUIRE(load<PaperShape>(good) == Status::Ok);
  Bytes b = good;
  std::size_t refused = 0, wrong_reason = 0;
  for (std::size_t byte = 0; byte < b.size(); ++byte) {
    const Status want = expected_for_flip(byte);
    for (int bit = 0; bit < 8; ++bit) {
      b[byte] ^= static_cast<std::uint8_t>(1u << bit);
      const Status got = load<PaperShape>(b);
      b[byte] = good[byte];
      refused += got != Status::Ok ? 1u : 0u;
      if (got != want) {
        ++wrong_reason;
        UNSCOPED_INFO("byte " << byte << " bit " << bit << ": " << adp::blob::status_name(got) << ", want "
                              << adp::blob::status_name(want));
      }
    }
  }
  CHECK(refused == 8 * good.size());
  CHECK(wrong_reason == 0);
  CHECK(b == good);
}

TEST_CASE("Every truncation and any extension is refused", "[blob]") {
  const Bytes good = blob_of(valid_params<PaperShape>());
  const std::size_t min_size = adp::blob::kHeaderBytes + adp::blob::kCrcBytes;
  std::size_t wrong = 0;
  for (std::size_t len = 0; len < good.size(); ++len) {
    const Bytes b(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(len));
    Params<PaperShape> out{};
    const Status got = adp::blob::load(len == 0 ? nullptr : b.data(), len, out);
    const Status want = len < min_size ? Status::TooShort : Status::BadLength;
    wrong += got == want ? 0u : 1u;
  }
  CHECK(wrong == 0);
  // A truncation whose header was patched to its new length is caught by
  // the shape's size (and so never reads past the end).
  for (std::size_t len = min_size; len < good.size(); len += 37) {
    Bytes b(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(len));
    put_u32(b, 8, static_cast<std::uint32_t>(len));
    reseal(b);
    CHECK(load<PaperShape>(b) == Status::BadLength);
  }
  Bytes longer = good;
  longer.push_back(0);
  CHECK(load<PaperShape>(longer) == Status::BadLength);
  Params<PaperShape> out{};
  CHECK(adp::blob::load(nullptr, good.size(), out) == Status::TooShort);
}

TEST_CASE("A blob of another shape is refused as ShapeMismatch", "[blob]") {
  CHECK(load<PaperShape>(blob_of(valid_params<WideShape>())) == Status::ShapeMismatch);
  CHECK(load<WideShape>(blob_of(valid_params<PaperShape>())) == Status::ShapeMismatch);
  CHECK(load<PaperShape>(blob_of(valid_params<MultiShape>())) == Status::ShapeMismatch);
  // Same byte length, different shape: for m = 1 the action and critic
  // hidden sizes cost the same floats, so only the dims tell them apart.
  using A = Shape<2, 1, 16, 8, 12>;
  using B = Shape<2, 1, 8, 16, 12>;
  static_assert(adp::blob::total_bytes(A::dims()) == adp::blob::total_bytes(B::dims()), "same size");
  CHECK(load<B>(blob_of(valid_params<A>())) == Status::ShapeMismatch);
  CHECK(load<A>(blob_of(valid_params<A>())) == Status::Ok);
  // Same for a table size change compensated nowhere: the length differs.
  CHECK(load<Shape<2, 1, 8, 8, 12, 64>>(blob_of(valid_params<PaperShape>())) == Status::ShapeMismatch);
}

TEST_CASE("A NaN or Inf in any float, CRC recomputed, is refused as NonFinite", "[blob]") {
  const auto d = PaperShape::dims();
  const Bytes good = blob_of(valid_params<PaperShape>());
  const float specials[] = {std::numeric_limits<float>::quiet_NaN(), -std::numeric_limits<float>::quiet_NaN(),
                            std::numeric_limits<float>::signaling_NaN(), std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity()};
  std::size_t wrong = 0, tried = 0;
  for (std::size_t s = 0; s < adp::blob::kSectionCount; ++s) {
    const auto id = static_cast<Section>(s);
    for (std::size_t i = 0; i < adp::blob::section_size(id, d); ++i) {
      for (float x : specials) {
        Bytes b = good;
        std::uint32_t bits;
        std::memcpy(&bits, &x, 4);
        put_u32(b, float_offset(d, id, i), bits);
        reseal(b);
        // The default controller does not read the Adaptation section; the
        // adaptive one refuses it there.
        const Status got = id == Section::Adaptation ? load_adaptive<PaperShape>(b) : load<PaperShape>(b);
        ++tried;
        if (got != Status::NonFinite) {
          ++wrong;
          UNSCOPED_INFO(adp::blobio::section_name(id)
                        << "[" << i << "] = " << x << ": " << adp::blob::status_name(got));
        }
      }
    }
  }
  CHECK(tried == 5 * adp::blob::payload_floats(d));
  CHECK(wrong == 0);
}

TEST_CASE("Semantic checks: non-monotone tables and inconsistent limits", "[blob]") {
  using P = Params<MultiShape>;
  const P good = valid_params<MultiShape>(9u);
  REQUIRE(load<MultiShape>(blob_of(good)) == Status::Ok);
  auto refused_as = [&](auto&& edit) {
    P p = good;
    edit(p);
    return load<MultiShape>(blob_of(p));
  };
  constexpr int L = MultiShape::lut_points;

  SECTION("non-monotone table, valid CRC -> NotMonotone") {
    for (int j = 0; j < MultiShape::m; ++j) {
      INFO("input " << j);
      CHECK(refused_as([j](P& p) { std::swap(p.table[j].v_pos[3], p.table[j].v_pos[4]); }) == Status::NotMonotone);
      CHECK(refused_as([j](P& p) { std::swap(p.table[j].v_neg[3], p.table[j].v_neg[4]); }) == Status::NotMonotone);
      CHECK(refused_as([j](P& p) { p.table[j].v_pos[L - 1] = p.table[j].v_pos[L - 2]; }) == Status::NotMonotone);
      CHECK(refused_as([j](P& p) { p.table[j].v_neg[1] = p.table[j].v_neg[0]; }) == Status::NotMonotone);
      CHECK(refused_as([j](P& p) { std::swap(p.table[j].w_pos[5], p.table[j].w_pos[6]); }) == Status::NotMonotone);
      CHECK(refused_as([j](P& p) { std::swap(p.table[j].w_neg[5], p.table[j].w_neg[6]); }) == Status::NotMonotone);
      CHECK(refused_as([j](P& p) { p.table[j].w_pos[0] = 1e-3f; }) == Status::NotMonotone);
      // Band edges on the wrong side of 0, or the neutral command outside the band.
      CHECK(refused_as([j](P& p) {
              p.table[j].v_pos[0] = -0.01f;
              p.table[j].v_neg[0] = -0.02f;
              p.command_neutral[j] = -0.015f;
            }) == Status::NotMonotone);
      CHECK(refused_as([j](P& p) { p.command_neutral[j] = 0.5f; }) == Status::NotMonotone);
    }
  }
  SECTION("inverted or empty limits -> BadRange") {
    CHECK(refused_as([](P& p) { std::swap(p.command_min[1], p.command_max[1]); }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.command_max[0] = p.command_min[0]; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { std::swap(p.envelope_min[2], p.envelope_max[2]); }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.envelope_max[0] = p.envelope_min[0]; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { std::swap(p.table[1].u_min, p.table[1].u_max); }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.table[0].u_max = 0.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.state_scale[1] = 0.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.model_in_scale[4] = -1.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.model_out_scale[0] = 0.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.action_out_scale[1] = 0.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.gamma = 0.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.gamma = 1.5f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.critic_out_scale = 0.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.critic_out_offset = 1.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.critic_out_offset = -0.1f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) {
            p.fault_report_only = static_cast<float>(adp::fault_bit(adp::FaultCode::NonFiniteState));
          }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.fault_report_only = 32.5f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.fault_report_only = -1.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) {
            p.fault_report_only = static_cast<float>(adp::fault_bit(adp::FaultCode::ModelResidual) |
                                                     adp::fault_bit(adp::FaultCode::DeadlineMiss));
          }) == Status::Ok);
    CHECK(refused_as([](P& p) { p.r[3] = 0.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.q[4] = -1.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.residual_limit[2] = 0.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.spike_limit[0] = -1.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.monitor_ticks[adp::kFaultClear] = 2.5f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.monitor_ticks[adp::kTickBudget] = 0.0f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) { p.monitor_ticks[adp::kStuckWindow] = 1e8f; }) == Status::BadRange);
    CHECK(refused_as([](P& p) {
            p.command_neutral[0] = p.command_min[0] - 1.0f;
            p.table[0].v_neg[0] = p.command_neutral[0];
          }) == Status::BadRange);
  }
  SECTION("the edits above are the only reason: boundary values still load") {
    CHECK(refused_as([](P& p) { p.gamma = 1.0f; }) == Status::Ok);
    CHECK(refused_as([](P& p) { p.q[4] = 0.0f; }) == Status::Ok);
    CHECK(refused_as([](P& p) { p.monitor_ticks[adp::kFaultClear] = 1.0f; }) == Status::Ok);
    CHECK(refused_as([](P& p) { p.command_neutral[1] = p.table[1].v_pos[0]; }) == Status::Ok);
  }
}

TEST_CASE("The Adaptation section round-trips and every single-bit flip of an adaptive blob is refused", "[blob]") {
  const auto p = valid_params<PaperShape>(11u);
  const auto a = adaptation_on(p);
  const Bytes good = adp::blobio::write(PaperShape::dims(), adp::blobio::sections_of(p, a));
  REQUIRE(load_adaptive<PaperShape>(good) == Status::Ok);
  Params<PaperShape> q{};
  adp::AdaptationSettings<1> back{};
  REQUIRE(adp::blob::load(good.data(), good.size(), q) == Status::Ok);
  REQUIRE(adp::blob::load_adaptation(good.data(), good.size(), q, back) == Status::Ok);
  CHECK(std::memcmp(&back, &a, sizeof a) == 0);
  // Without settings the writer turns adaptation off, and that is valid.
  REQUIRE(load_adaptive<PaperShape>(blob_of(p)) == Status::Ok);
  Bytes b = good;
  std::size_t wrong = 0;
  for (std::size_t byte = 0; byte < b.size(); ++byte)
    for (int bit = 0; bit < 8; ++bit) {
      b[byte] ^= static_cast<std::uint8_t>(1u << bit);
      wrong += load_adaptive<PaperShape>(b) == expected_for_flip(byte) ? 0u : 1u;
      b[byte] = good[byte];
    }
  CHECK(wrong == 0);
}

TEST_CASE("Adaptation settings: every range and setting checked against the parameters", "[blob]") {
  using P = Params<MultiShape>;
  using A = adp::AdaptationSettings<MultiShape::m>;
  const P p = valid_params<MultiShape>(9u);
  const A good = adaptation_on(p);
  REQUIRE(adp::blob::check_adaptation(p, good) == Status::Ok);
  auto refused_as = [&](auto&& edit) {
    A a = good;
    edit(a);
    return load_adaptive<MultiShape>(adp::blobio::write(MultiShape::dims(), adp::blobio::sections_of(p, a)));
  };
  using namespace adp;
  CHECK(refused_as([](A& a) { a.setting(kAdaptEnabled) = 0.5f; }) == Status::BadRange);
  CHECK(refused_as([](A& a) { a.setting(kAdaptEnabled) = 2.0f; }) == Status::BadRange);
  CHECK(refused_as([](A& a) { a.setting(kAdaptForgetting) = 0.4f; }) == Status::BadRange);
  CHECK(refused_as([](A& a) { a.setting(kAdaptForgetting) = 1.01f; }) == Status::BadRange);
  CHECK(refused_as([](A& a) { a.setting(kAdaptCovariance) = 0.0f; }) == Status::BadRange);
  CHECK(refused_as([](A& a) { a.setting(kAdaptCovariance) = 2.0e6f; }) == Status::BadRange);
  CHECK(refused_as([](A& a) { a.setting(kAdaptEdgeTicks) = 0.0f; }) == Status::BadRange);
  CHECK(refused_as([](A& a) { a.setting(kAdaptEdgeTicks) = 2.5f; }) == Status::BadRange);
  for (int j = 0; j < MultiShape::m; ++j)
    for (int s = 0; s < 2; ++s) {
      INFO("input " << j << " side " << s);
      CHECK(refused_as([=](A& a) { a.range(j)[kGainMin + 2 * s] = 0.0f; }) == Status::BadRange);
      CHECK(refused_as([=](A& a) { a.range(j)[kGainMin + 2 * s] = 1.1f; }) == Status::BadRange);
      CHECK(refused_as([=](A& a) { a.range(j)[kGainMax + 2 * s] = 0.9f; }) == Status::BadRange);
      CHECK(refused_as([=](A& a) { a.range(j)[kGainMax + 2 * s] = 17.0f; }) == Status::BadRange);
      CHECK(refused_as([=](A& a) { a.range(j)[kShiftMin + 2 * s] = 0.01f; }) == Status::BadRange);
      CHECK(refused_as([=](A& a) { a.range(j)[kShiftMax + 2 * s] = -0.01f; }) == Status::BadRange);
    }
  // An adapted band that loses the neutral command or leaves the limits.
  CHECK(refused_as([&](A& a) { a.range(0)[kShiftMax] = -p.table[0].v_neg[0] + 0.01f; }) == Status::BadRange);
  CHECK(refused_as([&](A& a) { a.range(1)[kShiftMin + 2] = -p.table[1].v_pos[0] - 0.01f; }) == Status::BadRange);
  CHECK(refused_as([&](A& a) { a.range(0)[kShiftMin] = p.command_min[0] - p.table[0].v_neg[0] - 0.01f; }) ==
        Status::BadRange);
  CHECK(refused_as([&](A& a) { a.range(1)[kShiftMax + 2] = p.command_max[1] - p.table[1].v_pos[0] + 0.01f; }) ==
        Status::BadRange);
  SECTION("boundary values still load") {
    CHECK(refused_as([](A& a) { a.setting(kAdaptForgetting) = 1.0f; }) == Status::Ok);
    CHECK(refused_as([](A& a) { a.setting(kAdaptForgetting) = 0.5f; }) == Status::Ok);
    CHECK(refused_as([](A& a) { a.setting(kAdaptEdgeTicks) = 1.0f; }) == Status::Ok);
    CHECK(refused_as([](A& a) { a.range(0)[kGainMin] = a.range(0)[kGainMax] = 1.0f; }) == Status::Ok);
    CHECK(refused_as([&](A& a) { a.range(0)[kShiftMax] = -p.table[0].v_neg[0]; }) ==
          Status::Ok);  // b_l + d up to neutral 0
  }
}
