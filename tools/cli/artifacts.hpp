// The files that pass between verbs: identified.json (identify -> train,
// export) and trained.json (train -> export). Weights are stored as full
// precision decimal numbers, so a reload is exact. Each carries its
// provenance (provenance.hpp); each is read back through the checked layer
// (json_in.hpp), so a damaged file is one error naming the file and the key,
// never a crash or a read out of bounds.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "adp/hdp/hdp.hpp"
#include "adp/trainer/identify.hpp"
#include "coverage.hpp"
#include "json_in.hpp"

namespace adp::cli {

struct Config;
using nlohmann::json;

// Identification plus what the monitors need from the data (the largest
// one-tick state change seen in the log), how much of the log it used, where
// the log covers the envelope, and what the reader made of the log.
struct IdentifyResult {
  trainer::Identification identification;
  Eigen::VectorXd max_increment;
  long long log_transitions = 0;   // rows of the log
  long long used_transitions = 0;  // rows identification used (evenly spaced when fewer)
  Coverage coverage;
  json data_log = json::object();
  // The log lines of the transitions the model fit left out (its outliers,
  // trainer::ModelIdentification::outliers), where the log has lines.
  std::vector<int> outlier_lines;
  // Read from a file (read_identified): that file's artifact_fingerprint,
  // which a training made from it records; empty when made in memory.
  std::string fingerprint;
};

json to_json(const trainer::Network& net);
// A network of in inputs and out outputs with the given output activation,
// hidden units in [1, 4096]; the JSON's sizes must say so.
trainer::Network mlp_from_json(const JsonIn& j, int in, int out, trainer::Activation activation);

json identified_to_json(const IdentifyResult& id);
// Checked against the config's dimensions (n, m); the table may have any
// number of nodes from 2 (export compares it with networks.lut_points).
IdentifyResult identified_from_json(const JsonIn& j, const Config& c);

json hdp_to_json(const hdp::Result& r);
hdp::Result hdp_from_json(const JsonIn& j, const Config& c);

// The artifact files: size limit, JSON, provenance against the config's
// settings (refused unless force), then the checked decoding.
IdentifyResult read_identified(const std::string& path, const Config& c, bool force);
// The same for trained.json; identification: where to put the fingerprint
// of the identification it records it was trained on ("" if none).
hdp::Result read_trained(const std::string& path, const Config& c, bool force, std::string* identification = nullptr);
// What identified.json says of its log: its fingerprint ("" from an older
// adp) and a few words naming it ("4000 transitions of 'log.csv'").
std::string identified_log_fingerprint(const IdentifyResult& id);
std::string identified_log_text(const IdentifyResult& id);

// A parameter blob file: size limit, header and CRC (a blob of another
// format version is refused naming both versions), then its provenance
// against the config's settings (refused unless force).
std::vector<std::uint8_t> read_blob(const std::string& path, const Config& c, bool force);

// The HDP view of an identification: model, dead-zone and inverse as
// functions (the inverse is the identified table, as in the firmware).
hdp::IdentifiedPlant hdp_problem(const trainer::Identification& id);

}  // namespace adp::cli
