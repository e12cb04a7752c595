// The files that pass between verbs: identified.json (identify -> train,
// export) and trained.json (train -> export). Weights are stored as full
// precision decimal numbers, so a reload is exact.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "adp/hdp/hdp.hpp"
#include "adp/trainer/identify.hpp"

namespace adp::cli {

using nlohmann::json;

json to_json(const trainer::Network& net);
trainer::Network mlp_from_json(const json& j);

json identification_to_json(const trainer::Identification& id);
trainer::Identification identification_from_json(const json& j);

json hdp_to_json(const hdp::Result& r);
hdp::Result hdp_from_json(const json& j);

json read_json(const std::string& path);
void write_json(const std::string& path, const json& j);

// The HDP view of an identification: model, dead-zone and inverse as
// functions (the inverse is the identified table, as in the firmware).
hdp::IdentifiedPlant hdp_problem(const trainer::Identification& id);

}  // namespace adp::cli
