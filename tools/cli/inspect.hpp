// adp inspect: what a parameter blob holds, for people and for scripts.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

namespace adp::cli {

// The blob's header fields, its dims, the firmware reader's verdict
// ("validation": a blob::status_name, or null when no controller of that
// shape is compiled into the host tools) and every section in blob order
// with its byte offset, shape and values (a non-finite value is null); the
// schema is in docs/blob-format.md. Throws std::runtime_error if the header,
// length or CRC is wrong.
nlohmann::json inspect_blob(const std::vector<std::uint8_t>& bytes);

void register_inspect_verb(CLI::App& app);

}  // namespace adp::cli
