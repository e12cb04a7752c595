#include "provenance.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "adp/blob_reader.hpp"
#include "adp/files/files.hpp"
#include "blob_io.hpp"
#include "json_in.hpp"
#include "resources.hpp"
#include "text.hpp"

namespace adp::cli {

namespace {

std::string num(double v) { return fmt::format("{}", v); }

std::string vec(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v(i));
  return s + "]";
}

std::string mat(const Eigen::MatrixXd& M) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < M.rows(); ++r) s += (r ? ", " : "") + vec(M.row(r).transpose());
  return s + "]";
}

std::string strings(const std::vector<std::string>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", \"" : "\"") + v[i] + "\"";
  return s + "]";
}

const char* verb_of(Stage s) {
  switch (s) {
    case Stage::Identify: return "adp identify";
    case Stage::Train: return "adp train";
    case Stage::Export: return "adp export";
  }
  return "adp";
}

}  // namespace

const char* stage_name(Stage s) {
  switch (s) {
    case Stage::Identify: return "identification";
    case Stage::Train: return "training";
    case Stage::Export: return "export";
  }
  return "?";
}

std::vector<std::pair<std::string, std::string>> stage_settings(const Config& c, Stage s) {
  std::vector<std::pair<std::string, std::string>> out{
      {"n", std::to_string(c.n)},
      {"m", std::to_string(c.m)},
      {"seed", std::to_string(c.seed)},
      {"cost.R", mat(c.R)},
      {"cost.n_star", std::to_string(c.n_star)},
      {"actuator.command_min", vec(c.command_min)},
      {"actuator.command_max", vec(c.command_max)},
      {"networks.model_hidden", std::to_string(c.model_hidden)},
      {"networks.dead_zone_hidden", std::to_string(c.dead_zone_hidden)},
      {"networks.lut_points", std::to_string(c.lut_points)},
      {"collect.max_transitions", std::to_string(c.collect_max_transitions)},
      // identify.max_bad_rows only decides whether a log is refused, so it
      // is left out: it never changes an identification.
      {"identify.output_noise", c.identify.output_noise < 0 ? "estimate" : num(c.identify.output_noise)},
      {"identify.confidence", num(c.identify.confidence)},
      {"identify.holdout", num(c.identify.holdout)},
      {"identify.holdout_block", std::to_string(c.identify.holdout_block)},
      {"identify.coverage_cells", std::to_string(c.identify.coverage_cells)},
      {"identify.coverage_min_samples", std::to_string(c.identify.coverage_min_samples)},
  };
  if (s == Stage::Identify) return out;
  const std::vector<std::pair<std::string, std::string>> train{
      {"cost.gamma", num(c.gamma)},
      {"cost.Q", mat(c.Q)},
      {"networks.critic_hidden", std::to_string(c.critic_hidden)},
      {"networks.action_hidden", std::to_string(c.action_hidden)},
      {"envelope.train_min", vec(c.train_min)},
      {"envelope.train_max", vec(c.train_max)},
      {"train.optimizer", hdp::to_string(c.train_optimizer)},
      {"train.critic_learning_rate", num(c.critic_learning_rate)},
      {"train.action_learning_rate", num(c.action_learning_rate)},
      {"train.iterations", std::to_string(c.iterations)},
      {"train.until_converged", c.until_converged ? "true" : "false"},
      {"train.max_iterations", std::to_string(c.max_iterations)},
      {"train.samples", std::to_string(c.train_samples)},
      {"train.coverage_margin", std::to_string(c.coverage_margin)},
      {"train.critic_weight_floor", num(c.critic_weight_floor)},
  };
  out.insert(out.end(), train.begin(), train.end());
  if (s == Stage::Train) return out;
  const std::vector<std::pair<std::string, std::string>> exported{
      {"envelope.fault_min", vec(c.fault_min)},
      {"envelope.fault_max", vec(c.fault_max)},
      {"monitor.residual_persist", std::to_string(c.residual_persist)},
      {"monitor.fault_clear", std::to_string(c.fault_clear)},
      {"monitor.stuck_window", std::to_string(c.stuck_window)},
      {"monitor.tick_budget", std::to_string(c.tick_budget)},
      {"monitor.residual_sigmas", num(c.residual_sigmas)},
      {"monitor.residual_floor", num(c.residual_floor)},
      {"monitor.bias_window", std::to_string(c.bias_window)},
      {"monitor.bias_sigmas", num(c.bias_sigmas)},
      {"monitor.report_only", strings(c.report_only)},
      // The Adaptation section's settings (adapt.output_sensor is the
      // HAL's, not the blob's).
      {"adapt.enabled", c.adapt ? "true" : "false"},
      {"adapt.forgetting", num(c.adapt_forgetting)},
      {"adapt.covariance", num(c.adapt_covariance)},
      {"adapt.edge_ticks", std::to_string(c.adapt_edge_ticks)},
      {"adapt.gain_range", num(c.adapt_gain_min) + "," + num(c.adapt_gain_max)},
      {"adapt.breakpoint_range", num(c.adapt_breakpoint_range)},
  };
  out.insert(out.end(), exported.begin(), exported.end());
  return out;
}

std::uint64_t settings_hash(const Config& c, Stage s) {
  std::uint64_t h = files::fnv1a64("adp settings 1\n");
  for (const auto& [k, v] : stage_settings(c, s)) h = files::fnv1a64(k + "=" + v + "\n", h);
  return h;
}

json provenance(const Config& c, const std::string& verb, Stage s) {
  json settings = json::object();
  for (const auto& [k, v] : stage_settings(c, s)) settings[k] = v;
  return json{{"made_by", "adp " + verb},
              {"config", c.name},
              {"stage", stage_name(s)},
              {"settings_hash", files::hex64(settings_hash(c, s))},
              {"settings", settings}};
}

std::string csv_provenance_line(const Config& c, const std::string& verb, const std::string& detail) {
  return "# adp " + verb + ": config " + c.name + ", settings " + files::hex64(settings_hash(c, Stage::Export)) +
         (detail.empty() ? "" : ", " + detail) + "\n";
}

void warn(const std::string& text) {
  Progress::clear_line();
  std::fprintf(stderr, "adp: warning: %s\n", text.c_str());
}

void check_provenance(const json& artifact, const std::string& file, const Config& c, Stage s, bool force) {
  const std::string hint = std::string("make it again with ") + verb_of(s) + " from this config, or pass --force";
  if (!artifact.is_object() || !artifact.contains("provenance")) {
    const std::string msg = file + " has no provenance record (made by an older adp, or by hand)";
    if (force) return warn(msg + "; used anyway (--force)");
    throw std::runtime_error(msg + ": " + hint + " to use it anyway");
  }
  const JsonIn p = JsonIn(artifact, file)["provenance"];
  // Another stage's artifact (trained.json given as --identified) is no
  // matter of settings, and --force cannot make it one.
  if (p.has("stage") && p["stage"].raw().is_string() && p["stage"].string() != stage_name(s)) {
    const std::string by = p.has("made_by") && p["made_by"].raw().is_string() ? p["made_by"].string() : "adp";
    throw std::runtime_error(file + " is not " +
                             (s == Stage::Identify ? std::string("an identification (the identified.json of ")
                                                   : std::string("a training result (the trained.json of ")) +
                             verb_of(s) + "): it is an output of " + printable(by, 40) + " (provenance stage '" +
                             printable(p["stage"].string(), 40) + "')");
  }
  const std::string theirs = p["settings_hash"].string();
  const std::string ours = files::hex64(settings_hash(c, s));
  if (theirs == ours) return;
  const std::string other = p["config"].string();
  // Which settings differ, where the artifact lists them.
  std::string diff;
  int shown = 0, differing = 0;
  if (p.has("settings") && p["settings"].raw().is_object()) {
    const json& there = p["settings"].raw();
    for (const auto& [k, v] : stage_settings(c, s)) {
      const std::string t = there.contains(k) && there[k].is_string() ? there[k].get<std::string>() : "(none)";
      if (t == v) continue;
      ++differing;
      if (shown++ < 3) diff += (diff.empty() ? "" : "; ") + k + " " + printable(t, 40) + " there, " + v + " here";
    }
    if (differing > shown) diff += "; " + std::to_string(differing - shown) + " more";
  }
  const std::string msg = file + " was made from config '" + printable(other) + "' with other " + stage_name(s) +
                          " settings than config '" + c.name + "' (" +
                          (diff.empty() ? "settings " + printable(theirs, 20) + " there, " + ours + " here" : diff) +
                          ")";
  if (force) return warn(msg + "; used anyway (--force)");
  throw std::runtime_error(msg + ": " + hint + " to use it anyway");
}

void check_blob_provenance(const std::vector<std::uint8_t>& blob, const std::string& file, const Config& c,
                           bool force) {
  const blobio::Decoded d = blobio::read(blob);
  const std::uint64_t ours = settings_hash(c, Stage::Export);
  if (d.provenance.settings_hash == ours) return;
  const std::string hint = "export it again from this config, or pass --force to use it anyway";
  std::string msg;
  if (d.provenance.settings_hash == 0 && d.provenance.config.empty())
    msg = file + " has no provenance (it was not exported by adp export)";
  else
    msg = file + " was exported from config '" + printable(d.provenance.config) + "' (settings " +
          files::hex64(d.provenance.settings_hash) + "), not from the settings of config '" + c.name + "' (" +
          files::hex64(ours) + ")";
  if (force) return warn(msg + "; used anyway (--force)");
  throw std::runtime_error(msg + ": " + hint);
}

namespace {

// A JSON value's text with every number written as a double, so that a
// tool that writes 2.0 as 2 (jq) changes no hash.
std::string canonical_text(json j) {
  const std::function<void(json&)> walk = [&walk](json& v) {
    if (v.is_number_integer() || v.is_number_unsigned()) v = v.get<double>();
    if (v.is_structured())
      for (json& e : v) walk(e);
  };
  walk(j);
  return j.dump();
}

// The hash of a JSON artifact without its provenance: what edits change.
std::string content_hash(const json& artifact) {
  if (!artifact.is_object() || !artifact.contains("provenance"))
    return files::hex64(files::fnv1a64(canonical_text(artifact)));
  json content = artifact;
  content.erase("provenance");
  return files::hex64(files::fnv1a64(canonical_text(std::move(content))));
}

}  // namespace

std::string artifact_fingerprint(const json& artifact) {
  // Of what identified.json says of its log, only the log's own fingerprint:
  // not how its path was typed, nor what a log collected in memory leaves
  // unsaid.
  if (!artifact.is_object() || !artifact.contains("data_log") || !artifact["data_log"].is_object())
    return content_hash(artifact);
  json reduced = artifact;
  reduced["data_log"] = json::object();
  if (artifact["data_log"].contains("fingerprint"))
    reduced["data_log"]["fingerprint"] = artifact["data_log"]["fingerprint"];
  return content_hash(reduced);
}

bool is_fingerprint(std::string_view text) {
  return text.size() == kFingerprintDigits && std::all_of(text.begin(), text.end(), [](char ch) {
           return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f');
         });
}

void check_made_from(const std::string& recorded, const std::string& actual, const std::string& msg,
                     const std::string& hint, bool force) {
  if (recorded.empty() || recorded == actual) return;
  if (force) return warn(msg + "; used anyway (--force)");
  throw std::runtime_error(msg + ": " + hint + ", or pass --force to use it anyway");
}

namespace {

constexpr std::string_view kContentTag = " [content ";
constexpr std::size_t kHexDigits = kFingerprintDigits;

// What the first line of a CSV or header says of its content: nothing (no
// "[content" in it, in any case: an older adp's), a hash (the tag as adp
// writes it, at the very end), or a tag that was changed since ("!").
std::string recorded_line_hash(std::string_view first_line) {
  std::string lower(first_line);
  for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (lower.find("[content") == std::string::npos) return "";
  const std::size_t tail = kContentTag.size() + kHexDigits + 1;
  if (first_line.size() < tail || first_line.back() != ']' ||
      first_line.substr(first_line.size() - tail, kContentTag.size()) != kContentTag)
    return "!";
  const std::string_view hex = first_line.substr(first_line.size() - kHexDigits - 1, kHexDigits);
  return is_fingerprint(hex) ? std::string(hex) : "!";
}

}  // namespace

std::string with_content_hash(std::string_view text, bool is_json) {
  if (is_json) {
    json j = json::parse(text.begin(), text.end(), nullptr, false);
    if (!j.is_object() || !j.contains("provenance") || !j["provenance"].is_object()) return std::string(text);
    j["provenance"]["content"] = content_hash(j);
    return json_text(j);
  }
  const std::size_t end = text.find('\n');
  if (end == std::string_view::npos || !(text.rfind("# adp ", 0) == 0 || text.rfind("// Generated by", 0) == 0))
    return std::string(text);
  // The hash covers the first line as written (before its tag) and every
  // byte after it; built in one string (a data log may be large).
  const std::string_view first = text.substr(0, end), rest = text.substr(end + 1);
  const std::uint64_t h = files::fnv1a64(rest, files::fnv1a64("\n", files::fnv1a64(first)));
  std::string out;
  out.reserve(text.size() + kContentTag.size() + kHexDigits + 1);
  out.append(first).append(kContentTag).append(files::hex64(h)).append("]\n").append(rest);
  return out;
}

bool edited_since_made(const std::string& path, bool is_json) {
  try {
    if (is_json) {
      const json j = read_json_file(path, input_limits().artifact, "file");
      if (!j.is_object() || !j.contains("provenance") || !j["provenance"].is_object()) return false;
      // A content of another type was changed since too.
      const json& p = j["provenance"];
      if (!p.contains("content")) return false;
      return !p["content"].is_string() || p["content"].get<std::string>() != content_hash(j);
    }
    // The first line (up to a LF or the end; adp's are short, and one over
    // 64 KiB is read as carrying no tag), then a hash of it without its tag
    // and of the rest as it streams by (a data log may be large). Line ends
    // turned to CRLF since (a CR after the tag), CR alone (one long line
    // whose tag is not at its end), or a file cut after its first line: an
    // edit. (A tag removed reads as an older adp's file, and an
    // older adp's first line that happens to hold "[content" as edited.)
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::string first;
    char ch = 0;
    while (first.size() < (1u << 16) && in.get(ch) && ch != '\n') first += ch;
    const std::string want = recorded_line_hash(first);
    if (want.empty()) return false;
    if (want == "!") return true;
    const bool cut = ch != '\n';  // no line end after it
    const std::string_view before_tag(first.data(), first.size() - kContentTag.size() - kHexDigits - 1);
    std::uint64_t h = files::fnv1a64(before_tag);
    if (!cut) h = files::fnv1a64("\n", h);
    std::vector<char> buf(1 << 20);
    while (in) {
      in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
      h = files::fnv1a64(std::string_view(buf.data(), static_cast<std::size_t>(in.gcount())), h);
    }
    return files::hex64(h) != want;
  } catch (const std::exception&) {
    return false;
  }
}

std::string adp_maker_json(const std::string& path) {
  try {
    const json j = read_json_file(path, input_limits().artifact, "file");
    if (!j.is_object() || !j.contains("provenance") || !j["provenance"].is_object()) return "";
    const json& p = j["provenance"];
    if (!p.contains("made_by") || !p["made_by"].is_string()) return "";
    const std::string by = p["made_by"].get<std::string>();
    return by.rfind("adp ", 0) == 0 ? by : "";
  } catch (const std::exception&) {
    return "";
  }
}

// "# adp <verb>: ..." or "# adp <verb> ...": "adp <verb>".
std::string adp_maker_csv(const std::string& path) {
  const std::string head = files::read_head(path, 64);
  if (head.rfind("# adp ", 0) != 0) return "";
  const std::size_t end = head.find_first_of(": \n", 6);
  return end == std::string::npos || end == 6 ? "" : head.substr(2, end - 2);
}

bool adp_made_header(const std::string& path) {
  const std::string want = "// Generated by `adp export`";
  return files::read_head(path, want.size()) == want;
}

bool adp_made_blob(const std::string& path) {
  const std::string head = files::read_head(path, 4);
  return head.size() == 4 && blob::read_u32(reinterpret_cast<const std::uint8_t*>(head.data())) == blob::kMagic;
}

}  // namespace adp::cli
