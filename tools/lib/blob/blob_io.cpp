#include "blob_io.hpp"

#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "adp/blob_reader.hpp"

namespace adp::blobio {

namespace {
void put_u16(std::vector<std::uint8_t>& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v & 0xFF));
  b.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b.push_back(static_cast<std::uint8_t>((v >> (8 * k)) & 0xFF));
}
}  // namespace

const char* section_name(blob::Section s) {
  using blob::Section;
  switch (s) {
    case Section::StateOffset: return "state_offset";
    case Section::StateScale: return "state_scale";
    case Section::EnvelopeMin: return "envelope_min";
    case Section::EnvelopeMax: return "envelope_max";
    case Section::OutputMin: return "output_min";
    case Section::OutputMax: return "output_max";
    case Section::ActionOutOffset: return "action_out_offset";
    case Section::ActionOutScale: return "action_out_scale";
    case Section::CommandMin: return "command_min";
    case Section::CommandMax: return "command_max";
    case Section::CommandNeutral: return "command_neutral";
    case Section::Gamma: return "gamma";
    case Section::Q: return "q";
    case Section::R: return "r";
    case Section::ActionW1: return "action_w1";
    case Section::ActionB1: return "action_b1";
    case Section::ActionW2: return "action_w2";
    case Section::ActionB2: return "action_b2";
    case Section::CriticW1: return "critic_w1";
    case Section::CriticB1: return "critic_b1";
    case Section::CriticW2: return "critic_w2";
    case Section::CriticB2: return "critic_b2";
    case Section::CriticOutScale: return "critic_out_scale";
    case Section::CriticOutOffset: return "critic_out_offset";
    case Section::ModelInOffset: return "model_in_offset";
    case Section::ModelInScale: return "model_in_scale";
    case Section::ModelW1: return "model_w1";
    case Section::ModelB1: return "model_b1";
    case Section::ModelW2: return "model_w2";
    case Section::ModelB2: return "model_b2";
    case Section::ModelOutOffset: return "model_out_offset";
    case Section::ModelOutScale: return "model_out_scale";
    case Section::LutVPos: return "lut_v_pos";
    case Section::LutVNeg: return "lut_v_neg";
    case Section::LutWPos: return "lut_w_pos";
    case Section::LutWNeg: return "lut_w_neg";
    case Section::ResidualLimit: return "residual_limit";
    case Section::SpikeLimit: return "spike_limit";
    case Section::BiasLimit: return "bias_limit";
    case Section::MonitorTicks: return "monitor_ticks";
    case Section::FaultReportOnly: return "fault_report_only";
    case Section::RealTime: return "real_time";
    case Section::Adaptation: return "adaptation";
    case Section::Count: break;
  }
  return "?";
}

bool section_is_matrix(blob::Section s) {
  using blob::Section;
  switch (s) {
    case Section::Q:
    case Section::R:
    case Section::ActionW1:
    case Section::ActionW2:
    case Section::CriticW1:
    case Section::CriticW2:
    case Section::ModelW1:
    case Section::ModelW2:
    case Section::LutVPos:
    case Section::LutVNeg:
    case Section::LutWPos:
    case Section::LutWNeg: return true;
    default: return false;
  }
}

std::array<std::size_t, 2> section_shape(blob::Section s, const blob::Dims& d) {
  using blob::Section;
  const std::size_t n = d.n_states, m = d.m_inputs;
  switch (s) {
    case Section::Q: return {n, n};
    case Section::R: return {m, m};
    case Section::ActionW1: return {d.action_hidden, n};
    case Section::ActionW2: return {m, d.action_hidden};
    case Section::CriticW1: return {d.critic_hidden, n};
    case Section::CriticW2: return {1, d.critic_hidden};
    case Section::ModelW1: return {d.model_hidden, n + m};
    case Section::ModelW2: return {n, d.model_hidden};
    case Section::LutVPos:
    case Section::LutVNeg:
    case Section::LutWPos:
    case Section::LutWNeg: return {m, d.lut_points};
    default: return {blob::section_size(s, d), 1};
  }
}

std::vector<std::uint8_t> write(const blob::Dims& d, const Sections& sections, const Provenance& provenance) {
  if (provenance.config.size() >= blob::kProvenanceNameBytes || provenance.config.find('\0') != std::string::npos)
    throw std::invalid_argument("blob provenance: the config name '" + provenance.config + "' is longer than " +
                                std::to_string(blob::kProvenanceNameBytes - 1) + " bytes");
  std::vector<std::uint8_t> b;
  b.reserve(blob::total_bytes(d));
  put_u32(b, blob::kMagic);
  put_u16(b, blob::kVersion);
  put_u16(b, blob::kHeaderBytes);
  put_u32(b, static_cast<std::uint32_t>(blob::total_bytes(d)));
  for (std::uint16_t v : {d.n_states, d.m_inputs, d.action_hidden, d.critic_hidden, d.model_hidden, d.lut_points})
    put_u16(b, v);
  for (std::size_t i = 0; i < blob::kSectionCount; ++i) {
    const auto id = static_cast<blob::Section>(i);
    const std::size_t want = blob::section_size(id, d);
    if (sections[i].size() != want)
      throw std::invalid_argument(std::string("blob section ") + section_name(id) + " has " +
                                  std::to_string(sections[i].size()) + " values, expected " + std::to_string(want));
    for (float v : sections[i]) {
      std::uint32_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      put_u32(b, bits);
    }
  }
  for (int k = 0; k < 8; ++k) b.push_back(static_cast<std::uint8_t>((provenance.settings_hash >> (8 * k)) & 0xFF));
  std::size_t i = 0;
  for (; i < provenance.config.size(); ++i) b.push_back(static_cast<std::uint8_t>(provenance.config[i]));
  for (; i < blob::kProvenanceNameBytes; ++i) b.push_back(0);
  put_u32(b, blob::crc32(b.data(), b.size()));
  return b;
}

std::uint16_t version_of(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 6 || blob::read_u32(bytes.data()) != blob::kMagic) return 0;
  return blob::read_u16(bytes.data() + 4);
}

Decoded read(const std::vector<std::uint8_t>& bytes) {
  blob::Header h{};
  const blob::Status s = blob::read_header(bytes.data(), bytes.size(), h);
  if (s == blob::Status::BadVersion)
    throw std::runtime_error("parameter blob refused: it has format version " + std::to_string(h.version) +
                             ", this build reads version " + std::to_string(blob::kVersion) +
                             " (export it again with this adp)");
  if (s != blob::Status::Ok) throw std::runtime_error(std::string("parameter blob refused: ") + blob::status_name(s));
  Decoded out{h.dims, {}, {}};
  const std::uint8_t* p = bytes.data() + blob::kHeaderBytes;
  for (std::size_t i = 0; i < blob::kSectionCount; ++i) {
    const std::size_t count = blob::section_size(static_cast<blob::Section>(i), h.dims);
    out.sections[i].resize(count);
    for (std::size_t k = 0; k < count; ++k, p += 4) {
      const std::uint32_t bits = blob::read_u32(p);
      std::memcpy(&out.sections[i][k], &bits, 4);
    }
  }
  for (int k = 0; k < 8; ++k) out.provenance.settings_hash |= static_cast<std::uint64_t>(p[k]) << (8 * k);
  const char* name = reinterpret_cast<const char*>(p + 8);
  std::size_t len = 0;
  while (len < blob::kProvenanceNameBytes && name[len] != '\0') ++len;
  out.provenance.config.assign(name, len);
  return out;
}

}  // namespace adp::blobio
