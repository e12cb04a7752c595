// export: the firmware parameter blob and the constexpr header that bakes it
// into flash.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <cctype>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "adp/app/realtime.hpp"
#include "adp/blob_reader.hpp"
#include "adp/files/files.hpp"
#include "blob_io.hpp"
#include "blob_sections.hpp"
#include "provenance.hpp"
#include "shapes.hpp"

namespace adp::cli {

using blob::Section;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// The four blocks of a trainer network, in the firmware's Dense order.
void put_network(blobio::Sections& s, const trainer::Network& net, blob::Section w1, blob::Section b1, blob::Section w2,
                 blob::Section b2) {
  const VectorXd& p = net.params();
  blobio::at(s, w1) = floats(VectorXd(p.segment(net.w1_offset(), net.b1_offset() - net.w1_offset())));
  blobio::at(s, b1) = floats(VectorXd(p.segment(net.b1_offset(), net.w2_offset() - net.b1_offset())));
  blobio::at(s, w2) = floats(VectorXd(p.segment(net.w2_offset(), net.b2_offset() - net.w2_offset())));
  blobio::at(s, b2) = floats(VectorXd(p.segment(net.b2_offset(), net.parameter_count() - net.b2_offset())));
}

// The real-time application's link budget (app/realtime.hpp) for the
// record as the firmware of this shape is built: refuses a config whose
// telemetry the line cannot carry.
template <class S>
void check_link_budget(const Config& c, const Params<S>& p) {
  const app::LinkBudget b = app::link_budget(p);
  if (b.fits) return;
  const std::size_t frame = app::telemetry_wire_bytes<S::n, S::m>();
  const std::string want = b.min_decimation > 0
                               ? "set link.telemetry_decimation to at least " + std::to_string(b.min_decimation)
                               : "the status frames alone do not fit: raise link.baud";
  throw std::runtime_error(fmt::format(
      "{}: telemetry does not fit the link: {:.4g} frames/s of {} bytes and a status frame a second are {:.4g} "
      "bytes/s, {:.0f}% of {} baud carries {:.4g}; {}",
      c.path, b.frames_per_second, frame, b.bytes_per_second, 100.0 * app::kLinkShare, c.link_baud,
      b.capacity_bytes_per_second, want));
}

}  // namespace

std::vector<float> adaptation_section(const Config& c, const IdentifyResult& id) {
  std::vector<float> a = adaptation_settings(c);
  a.resize(kAdaptSettingCount + kAdaptRangeCount * static_cast<std::size_t>(c.m));
  for (int j = 0; j < c.m; ++j) {
    float* r = a.data() + kAdaptSettingCount + kAdaptRangeCount * static_cast<std::ptrdiff_t>(j);
    const auto& model = id.identification.dead_zone[static_cast<std::size_t>(j)].model;
    const double b[2] = {model.b_l(), model.b_r()};
    for (int s = 0; s < 2; ++s) {
      r[kGainMin + 2 * s] = static_cast<float>(c.adapt_gain_min);
      r[kGainMax + 2 * s] = static_cast<float>(c.adapt_gain_max);
      // Rounded towards 0, so the range never leaves the share asked for.
      const float reach = inward(VectorXd::Constant(1, c.adapt_breakpoint_range * std::abs(b[s])), false)[0];
      r[kShiftMin + 2 * s] = -reach;
      r[kShiftMax + 2 * s] = reach;
    }
  }
  return a;
}

MonitorLimits monitor_limits(const Config& c, const VectorXd& holdout_rms, const VectorXd& max_increment) {
  const VectorXd floor = VectorXd::Constant(c.n, c.residual_floor);
  return MonitorLimits{c.residual_sigmas * holdout_rms + floor, 2.0 * max_increment + floor,
                       c.bias_window * c.bias_sigmas * holdout_rms + floor};
}

namespace {

// Where a section's numbers come from, for an export error.
const char* origin(Section id) {
  const std::string name = blobio::section_name(id);
  if (name.rfind("action_", 0) == 0 || name.rfind("critic_", 0) == 0) return "the trained networks (--trained)";
  if (name.rfind("model_", 0) == 0 || name.rfind("lut_", 0) == 0 || name.rfind("output_", 0) == 0 ||
      name.find("_limit") != std::string::npos || name == "command_neutral" || name == "adaptation")
    return "the identification (--identified)";
  return "the config";
}

// For an export the firmware would refuse: the first section that holds a
// number a float cannot (a non-finite blob), or the table (not monotone),
// and where it came from; "" otherwise.
std::string culprit(const blobio::Sections& s, blob::Status st) {
  if (st == blob::Status::NonFinite) {
    for (int k = 0; k < static_cast<int>(Section::Count); ++k) {
      const auto id = static_cast<Section>(k);
      const std::vector<float>& v = blobio::at(s, id);
      for (std::size_t i = 0; i < v.size(); ++i)
        if (!std::isfinite(v[i]))
          return fmt::format(" (section {}, entry {}: a number a float cannot hold, from {})", blobio::section_name(id),
                             i, origin(id));
    }
  }
  if (st == blob::Status::NotMonotone)
    return " (the lut_v_pos and lut_v_neg tables, from the identification: --identified)";
  return "";
}

}  // namespace

std::vector<std::uint8_t> export_blob(const Config& c, const IdentifyResult& id, const hdp::Result& r) {
  const hdp::Options o = hdp_options(c);
  const auto& model = id.identification.model.net;
  blob::Dims d{static_cast<std::uint16_t>(c.n),
               static_cast<std::uint16_t>(c.m),
               static_cast<std::uint16_t>(r.action.hidden()),
               static_cast<std::uint16_t>(r.critic.hidden()),
               static_cast<std::uint16_t>(model.network().hidden()),
               static_cast<std::uint16_t>(c.lut_points)};
  blobio::Sections s = config_sections(c);
  auto set = [&](Section id_, std::vector<float> v) { blobio::at(s, id_) = std::move(v); };
  set(Section::StateOffset, floats(o.state_offset));
  set(Section::StateScale, floats(o.state_scale));
  VectorXd umin(c.m), umax(c.m), neutral(c.m);
  std::vector<float> vpos, vneg, wpos, wneg;
  for (int j = 0; j < c.m; ++j) {
    const auto& dz = id.identification.dead_zone[static_cast<std::size_t>(j)];
    const auto& t = dz.table;
    if (t.points() != c.lut_points)
      throw std::runtime_error("identified table has " + std::to_string(t.points()) + " points, the config " +
                               std::to_string(c.lut_points));
    umin(j) = t.u_min;
    umax(j) = t.u_max;
    // The neutral command: the middle of the identified dead band.
    neutral(j) = 0.5 * (dz.model.b_l() + dz.model.b_r());
    const auto a = floats(t.v_pos), b = floats(t.v_neg), cw = floats(t.w_pos), dw = floats(t.w_neg);
    vpos.insert(vpos.end(), a.begin(), a.end());
    vneg.insert(vneg.end(), b.begin(), b.end());
    wpos.insert(wpos.end(), cw.begin(), cw.end());
    wneg.insert(wneg.end(), dw.begin(), dw.end());
  }
  set(Section::OutputMin, floats(umin));
  set(Section::OutputMax, floats(umax));
  set(Section::ActionOutOffset, floats(r.action_out_offset));
  set(Section::ActionOutScale, floats(r.action_out_scale));
  set(Section::CommandNeutral, floats(neutral));
  put_network(s, r.action, Section::ActionW1, Section::ActionB1, Section::ActionW2, Section::ActionB2);
  put_network(s, r.critic, Section::CriticW1, Section::CriticB1, Section::CriticW2, Section::CriticB2);
  set(Section::CriticOutScale, {static_cast<float>(r.critic_scale)});
  set(Section::CriticOutOffset, {static_cast<float>(r.critic_offset)});
  set(Section::ModelInOffset, floats(model.in_offset()));
  set(Section::ModelInScale, floats(model.in_scale()));
  put_network(s, model.network(), Section::ModelW1, Section::ModelB1, Section::ModelW2, Section::ModelB2);
  set(Section::ModelOutOffset, floats(model.out_offset()));
  set(Section::ModelOutScale, floats(model.out_scale()));
  set(Section::LutVPos, vpos);
  set(Section::LutVNeg, vneg);
  set(Section::LutWPos, wpos);
  set(Section::LutWNeg, wneg);
  const MonitorLimits lim = monitor_limits(c, id.identification.model.holdout_rms, id.max_increment);
  set(Section::ResidualLimit, floats(lim.residual));
  set(Section::SpikeLimit, floats(lim.spike));
  set(Section::BiasLimit, floats(lim.bias));
  set(Section::Adaptation, adaptation_section(c, id));
  std::vector<std::uint8_t> bytes = blobio::write(d, s, blobio::Provenance{settings_hash(c, Stage::Export), c.name});
  // Refuse to export what the firmware would refuse to arm with.
  bool checked = false;
  if (shipped(d)) {
    with_shape(d, [&](auto shape) {
      using S = decltype(shape);
      auto p = std::make_unique<Params<S>>();
      blob::Status st = blob::load(bytes.data(), bytes.size(), *p);
      AdaptationSettings<S::m> adaptation{};
      if (st == blob::Status::Ok) st = blob::load_adaptation(bytes.data(), bytes.size(), *p, adaptation);
      if (st != blob::Status::Ok)
        throw std::runtime_error(std::string("exported blob would be refused by the firmware: ") +
                                 blob::status_name(st) + culprit(s, st));
      check_link_budget(c, *p);
      checked = true;
    });
  }
  if (!checked) blobio::read(bytes);  // header, length and CRC at least
  return bytes;
}

std::string header_file_name(const Config& c) { return "params_" + c.name + ".hpp"; }

std::string export_header(const Config& c, const std::vector<std::uint8_t>& bytes) {
  const blobio::Decoded dec = blobio::read(bytes);
  const blob::Dims& d = dec.dims;
  std::string ns;
  for (char ch : c.name) ns += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  if (!ns.empty() && std::isdigit(static_cast<unsigned char>(ns[0]))) ns = "s" + ns;
  std::ostringstream os;
  os << "// Generated by `adp export` from config '" << c.name << "' (settings "
     << files::hex64(settings_hash(c, Stage::Export)) << "). Do not edit: regenerate.\n"
     << "// The controller's parameter blob as constant data, for baking into flash.\n"
     << "// Load it with adp::Controller<ParamsShape, Hal>::init(kParams, sizeof kParams).\n"
     << "#pragma once\n\n#include <cstdint>\n\n#include \"adp/params.hpp\"\n\n"
     << "namespace adp::baked::" << ns << " {\n\n"
     << "using ParamsShape = adp::Shape<" << d.n_states << ", " << d.m_inputs << ", " << d.action_hidden << ", "
     << d.critic_hidden << ", " << d.model_hidden << ", " << d.lut_points << ">;\n"
     << "inline constexpr std::uint32_t kParamsCrc = 0x" << std::hex << blob::read_u32(bytes.data() + bytes.size() - 4)
     << std::dec << "u;\n"
     << "alignas(4) inline constexpr std::uint8_t kParams[" << bytes.size() << "] = {";
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i % 16 == 0) os << "\n   ";
    os << " 0x" << std::hex << (bytes[i] < 16 ? "0" : "") << static_cast<unsigned>(bytes[i]) << std::dec << ",";
  }
  os << "\n};\n\n}  // namespace adp::baked::" << ns << "\n";
  return os.str();
}

}  // namespace adp::cli
