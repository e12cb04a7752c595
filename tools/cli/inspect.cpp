// adp inspect: a parameter blob's header and sections, read by the one
// definition of the layout (adp/blob_layout.hpp, through blob_io).
#include "inspect.hpp"

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "adp/blob_reader.hpp"
#include "artifacts.hpp"
#include "blob_io.hpp"
#include "outputs.hpp"
#include "resources.hpp"
#include "shapes.hpp"

namespace adp::cli {

namespace {

// The firmware reader's verdict for a shape the host tools compile, or null.
json validation(const std::vector<std::uint8_t>& bytes, const blob::Dims& dims) {
  if (!shipped(dims)) return nullptr;
  json out;
  with_shape(dims, [&](auto shape) {
    using S = decltype(shape);
    auto p = std::make_unique<Params<S>>();
    out = blob::status_name(blob::load(bytes.data(), bytes.size(), *p));
  });
  return out;
}

std::string shape_text(const json& shape) {
  std::string s;
  for (const auto& d : shape) s += (s.empty() ? "" : "x") + std::to_string(d.get<std::size_t>());
  return s;
}

}  // namespace

json inspect_blob(const std::vector<std::uint8_t>& bytes) {
  const blobio::Decoded dec = blobio::read(bytes);
  const blob::Dims& d = dec.dims;
  json sections = json::array();
  std::size_t offset = blob::kHeaderBytes;
  for (std::size_t i = 0; i < blob::kSectionCount; ++i) {
    const auto id = static_cast<blob::Section>(i);
    const auto shape = blobio::section_shape(id, d);
    const std::vector<float>& values = dec.sections[i];
    json v = json::array();
    for (float f : values) v.push_back(std::isfinite(f) ? json(static_cast<double>(f)) : json(nullptr));
    sections.push_back(json{{"name", blobio::section_name(id)},
                            {"index", i},
                            {"offset", offset},
                            {"count", values.size()},
                            {"shape", blobio::section_is_matrix(id) ? json{shape[0], shape[1]} : json{shape[0]}},
                            {"values", v}});
    offset += 4 * values.size();
  }
  const std::uint32_t crc = blob::read_u32(bytes.data() + bytes.size() - blob::kCrcBytes);
  return json{{"magic", "ADPZ"},
              {"version", blob::kVersion},
              {"header_bytes", blob::kHeaderBytes},
              {"total_bytes", bytes.size()},
              {"crc32", fmt::format("0x{:08x}", crc)},
              {"dims",
               {{"n_states", d.n_states},
                {"m_inputs", d.m_inputs},
                {"action_hidden", d.action_hidden},
                {"critic_hidden", d.critic_hidden},
                {"model_hidden", d.model_hidden},
                {"lut_points", d.lut_points}}},
              {"exported_from",
               {{"config", dec.provenance.config}, {"settings_hash", files::hex64(dec.provenance.settings_hash)}}},
              {"validation", validation(bytes, d)},
              {"sections", sections}};
}

void register_inspect_verb(CLI::App& app) {
  struct Args {
    std::string params, json_out;
    bool force = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* s = app.add_subcommand("inspect", "A parameter blob's header fields and sections (shapes and values)");
  s->add_option("params", a->params, "Parameter blob (params.bin)")->required()->check(CLI::ExistingFile);
  CLI::Option* json_opt =
      s->add_option("--json", a->json_out, "Write the whole blob as JSON to this file, or to stdout without one")
          ->expected(0, 1);
  s->add_flag("--force", a->force, "Replace an existing --json file that adp did not make");
  s->callback([a, json_opt] {
    const bool to_file = json_opt->count() > 0 && !a->json_out.empty();
    Outputs outputs({{"params", a->params}}, a->force, "adp inspect");
    if (to_file) outputs.declare("--json", a->json_out, OutputKind::Json);
    const std::string text = files::read_file(a->params, input_limits().blob, "parameter blob", input_limit_hint());
    json out;
    try {
      out = inspect_blob(std::vector<std::uint8_t>(text.begin(), text.end()));
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(a->params + ": " + e.what());  // as sil, verify and faults name it
    }
    if (json_opt->count() > 0) {
      if (!to_file) {
        std::cout << json_text(out);
        return;
      }
      json file = out;
      file["provenance"] = {{"made_by", "adp inspect"}, {"blob", a->params}};
      outputs.write(a->json_out, json_text(file));
      outputs.commit();
    }
    const json& d = out["dims"];
    const json& v = out["validation"];
    fmt::print(
        "{}: {} version {}, {} bytes (header {}, CRC-32 {}), n={} m={} action {} critic {} model {} table {}; "
        "firmware reader: {}\n",
        a->params, out["magic"].get<std::string>(), out["version"].get<int>(), out["total_bytes"].get<int>(),
        out["header_bytes"].get<int>(), out["crc32"].get<std::string>(), d["n_states"].get<int>(),
        d["m_inputs"].get<int>(), d["action_hidden"].get<int>(), d["critic_hidden"].get<int>(),
        d["model_hidden"].get<int>(), d["lut_points"].get<int>(),
        v.is_null() ? std::string("no controller compiled for this shape") : v.get<std::string>());
    fmt::print("  {:>6}  {:<18} {:>6}  {:>13} {:>13}\n", "offset", "section", "shape", "min", "max");
    for (const json& sec : out["sections"]) {
      double lo = INFINITY, hi = -INFINITY;  // NOLINT(bugprone-narrowing-conversions): false positive, float widens
      bool nonfinite = false;
      for (const json& x : sec["values"]) {
        if (x.is_null()) {
          nonfinite = true;
          continue;
        }
        lo = std::min(lo, x.get<double>());
        hi = std::max(hi, x.get<double>());
      }
      fmt::print("  {:>6}  {:<18} {:>6}  {:>13.6g} {:>13.6g}{}\n", sec["offset"].get<std::size_t>(),
                 sec["name"].get<std::string>(), shape_text(sec["shape"]), lo, hi,
                 nonfinite ? "  (non-finite values)" : "");
    }
  });
}

}  // namespace adp::cli
