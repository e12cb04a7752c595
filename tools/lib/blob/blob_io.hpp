// Host-side reading and writing of the firmware parameter blob, at runtime
// shapes. The byte layout is the firmware's own (adp/blob_layout.hpp): the
// writer emits sections in enum order, and tests read the result back with
// the firmware reader.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "adp/adaptation.hpp"
#include "adp/blob_layout.hpp"
#include "adp/params.hpp"

namespace adp::blobio {

using Sections = std::array<std::vector<float>, blob::kSectionCount>;

inline std::vector<float>& at(Sections& s, blob::Section id) { return s[static_cast<std::size_t>(id)]; }
inline const std::vector<float>& at(const Sections& s, blob::Section id) { return s[static_cast<std::size_t>(id)]; }

// The blob's provenance section: the config it was exported from and the
// hash of the settings that shaped it (tools/cli/provenance.hpp). A
// settings_hash of 0 and an empty name: no provenance (a blob made by hand).
struct Provenance {
  std::uint64_t settings_hash = 0;
  std::string config;
};

// Throws std::invalid_argument naming the first section whose length is
// wrong, or a config name longer than blob::kProvenanceNameBytes - 1 bytes.
std::vector<std::uint8_t> write(const blob::Dims& dims, const Sections& sections, const Provenance& provenance = {});

struct Decoded {
  blob::Dims dims;
  Sections sections;
  Provenance provenance;
};

// Parses header, length and CRC (not the semantic checks, which need the
// compiled shape: use blob::load for those). Throws std::runtime_error with
// the firmware's reason text; a blob of another format version names both
// versions.
Decoded read(const std::vector<std::uint8_t>& bytes);

// The format version a blob's header claims (0 if it is too short or not a
// blob at all).
std::uint16_t version_of(const std::vector<std::uint8_t>& bytes);

// The sections of a compiled-shape parameter set and its adaptation
// settings (tests, header generation); without them, adaptation off.
template <class S>
Sections sections_of(const Params<S>& p, const AdaptationSettings<S::m>& adaptation) {
  Sections out;
  Params<S> copy = p;
  copy.for_each_float([&](blob::Section s, int, float& v) { at(out, s).push_back(v); });
  AdaptationSettings<S::m> a = adaptation;
  a.for_each_float([&](int, float& v) { at(out, blob::Section::Adaptation).push_back(v); });
  return out;
}
template <class S>
Sections sections_of(const Params<S>& p) {
  return sections_of(p, adaptation_off<S::m>());
}

const char* section_name(blob::Section s);

// How a section's floats are laid out: {rows, cols} of a row-major matrix
// (a weight matrix is outputs x inputs; a table section is inputs x nodes),
// or {count, 1} for a vector. rows * cols is blob::section_size(s, dims).
std::array<std::size_t, 2> section_shape(blob::Section s, const blob::Dims& dims);
bool section_is_matrix(blob::Section s);

}  // namespace adp::blobio
