// labels: per-case
// Artifacts carry their provenance: every output says adp made it and from
// which config; the JSON artifacts and the blob record a hash of only the
// settings identify, train and export consume (not the simulator's plant
// and dead-zone, not the run settings); a verb given an artifact made from
// other settings refuses it naming both configs (--force takes it, with a
// warning); the blob's provenance section is under the CRC but never parsed
// by the firmware; an older blob format is refused naming both versions.
#include <catch2/catch.hpp>

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "adp/blob_reader.hpp"
#include "adp/files/files.hpp"
#include "adp/params.hpp"
#include "blob_io.hpp"
#include "config.hpp"
#include "pipeline.hpp"
#include "provenance.hpp"
#include "support/adp_process.hpp"
#include "support/refusal.hpp"

namespace fs = std::filesystem;
using adp::cli::Stage;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using nlohmann::json;
using namespace test_support;

namespace {

// The config of `text`, loaded from a file in s.
adp::cli::Config config_of(const Sandbox& s, const std::string& text, const std::string& name = "c.toml") {
  write_text(s / name, text);
  return adp::cli::load_config((s / name).string());
}

std::uint64_t hash(const adp::cli::Config& c, Stage st) { return adp::cli::settings_hash(c, st); }

std::vector<std::uint8_t> bytes_of(const fs::path& p) {
  const std::string s = read_text(p);
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

void write_bytes(const fs::path& p, const std::vector<std::uint8_t>& b) {
  write_text(p, std::string(b.begin(), b.end()));
}

void reseal(std::vector<std::uint8_t>& b) {
  const std::uint32_t crc = adp::blob::crc32(b.data(), b.size() - 4);
  for (int k = 0; k < 4; ++k) b[b.size() - 4 + k] = static_cast<std::uint8_t>(crc >> (8 * k));
}

Result sil_with(const Sandbox& s, const std::string& config, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{"sil",     "--config", config, "--params", (chain() / "params.bin").string(),
                                "--steps", "20"};
  args.insert(args.end(), extra.begin(), extra.end());
  return run_adp(s, args);
}

// args (whose output is `out`) refused with one line holding every one of
// mentions and nothing written; then with --force, one warning line.
void check_refused_then_forced(const Sandbox& s, std::vector<std::string> args, const std::string& out,
                               const std::vector<std::string>& mentions) {
  const Result r = run_adp(s, args);
  INFO("stderr: " << r.err);
  CHECK(r.code == 1);
  CHECK(line_count(r.err) == 1);
  for (const std::string& m : mentions) CHECK_THAT(r.err, Contains(m));
  CHECK(!fs::exists(s / out));
  args.push_back("--force");
  const Result f = run_adp(s, args);
  INFO("stderr: " << f.err);
  CHECK(f.code == 0);
  CHECK(line_count(f.err) == 1);
  CHECK_THAT(f.err, StartsWith("adp: warning:") && Contains("used anyway (--force)"));
}

}  // namespace

TEST_CASE("the settings hash leaves out the plant and the dead-zone and the run and collect settings", "[unit]") {
  Sandbox s("ignored");
  const adp::cli::Config base = config_of(s, small_config_text());
  std::string t = small_config_text();
  t = edit(t, "dead_zone = [{ preset = \"paper-linear\" }]", "dead_zone = [{ preset = \"paper-linear\", b_r = 0.13 }]");
  t = edit(t, "[plant]\nmodel = \"example1\"", "[plant]\nmodel = \"pendulum\"");
  t = edit(t, "x0 = [1.0, -1.0]", "x0 = [0.5, 0.25]");
  t = edit(t, "steps = 200", "steps = 50");
  t = edit(t, "grid = 2", "grid = 3");
  // How the simulator is logged ([collect] but max_transitions) is not a
  // setting of identification: the log is its input.
  t = edit(t, "[collect]\nsamples = 1500",
           "[collect]\nsamples = 1600\nmode = \"trajectory\"\nepisode_length = 50\nsignal = \"prbs\"\n"
           "sensor_noise = 0.001\noutput_noise = 0.01\nlayout = \"per_tick\"");
  // Nor is the share of bad rows a log may have: it only refuses.
  t = edit(t, "[networks]\n", "[identify]\nmax_bad_rows = 0.1\n\n[networks]\n");
  const adp::cli::Config moved = config_of(s, t, "moved.toml");
  for (Stage st : {Stage::Identify, Stage::Train, Stage::Export}) CHECK(hash(moved, st) == hash(base, st));
}

TEST_CASE("the settings hash follows every setting identify and train and export consume", "[unit]") {
  Sandbox s("follows");
  const std::string base_text = small_config_text();
  const adp::cli::Config base = config_of(s, base_text);
  struct Change {
    const char* from;
    const char* to;
    Stage stage;  // the first stage whose hash must move
  };
  const std::vector<Change> changes{
      {"seed = 1", "seed = 2", Stage::Identify},
      {"R = [[0.05]]", "R = [[0.06]]", Stage::Identify},
      {"n_star = 1000", "n_star = 900", Stage::Identify},
      {"command_min = [-2.1]", "command_min = [-2.0]", Stage::Identify},
      {"model_hidden = 12", "model_hidden = 10", Stage::Identify},
      {"dead_zone_hidden = 12", "dead_zone_hidden = 10", Stage::Identify},
      {"[networks]\n", "[networks]\nlut_points = 65\n", Stage::Identify},
      {"[collect]\n", "[collect]\nmax_transitions = 1000\n", Stage::Identify},
      {"[networks]\n", "[identify]\nholdout = 0.25\n\n[networks]\n", Stage::Identify},
      {"[networks]\n", "[identify]\noutput_noise = 0.01\n\n[networks]\n", Stage::Identify},
      {"[networks]\n", "[identify]\nconfidence = 0.9\n\n[networks]\n", Stage::Identify},
      {"[networks]\n", "[identify]\nholdout_block = 40\n\n[networks]\n", Stage::Identify},
      {"[networks]\n", "[identify]\ncoverage_cells = 8\n\n[networks]\n", Stage::Identify},
      {"[networks]\n", "[identify]\ncoverage_min_samples = 4\n\n[networks]\n", Stage::Identify},
      {"samples = 300", "samples = 300\ncoverage_margin = 2", Stage::Train},
      {"samples = 300", "samples = 300\ncritic_weight_floor = 0.5", Stage::Train},
      {"\ngamma = 0.35", "\ngamma = 0.4", Stage::Train},
      {"Q = [[1.0, 0.0], [0.0, 1.0]]", "Q = [[2.0, 0.0], [0.0, 1.0]]", Stage::Train},
      {"critic_hidden = 8", "critic_hidden = 9", Stage::Train},
      {"action_hidden = 8", "action_hidden = 9", Stage::Train},
      {"train_min = [-2.0, -2.0]", "train_min = [-1.9, -2.0]", Stage::Train},
      {"optimizer = \"lm\"", "optimizer = \"adam\"", Stage::Train},
      {"critic_learning_rate = 0.05", "critic_learning_rate = 0.04", Stage::Train},
      {"iterations = 5", "iterations = 6", Stage::Train},
      {"samples = 300", "samples = 301", Stage::Train},
      {"fault_min = [-4.0, -4.0]", "fault_min = [-4.5, -4.0]", Stage::Export},
      {"[monitor]\n", "[monitor]\nresidual_sigmas = 7.0\n", Stage::Export},
      {"[monitor]\n", "[monitor]\nbias_window = 9\n", Stage::Export},
      {"report_only = [\"model_residual\"]", "report_only = []", Stage::Export},
      {"[monitor]\n", "[adapt]\nenabled = true\n\n[monitor]\n", Stage::Export},
      {"[monitor]\n", "[adapt]\nforgetting = 0.99\n\n[monitor]\n", Stage::Export},
      {"[monitor]\n", "[adapt]\ncovariance = 2.0\n\n[monitor]\n", Stage::Export},
      {"[monitor]\n", "[adapt]\nedge_ticks = 4\n\n[monitor]\n", Stage::Export},
      {"[monitor]\n", "[adapt]\ngain_range = [0.6, 1.5]\n\n[monitor]\n", Stage::Export},
      {"[monitor]\n", "[adapt]\nbreakpoint_range = 0.4\n\n[monitor]\n", Stage::Export},
  };
  int n = 0;
  for (const Change& ch : changes) {
    INFO(ch.to);
    const adp::cli::Config c = config_of(s, edit(base_text, ch.from, ch.to), "c" + std::to_string(n++) + ".toml");
    for (Stage st : {Stage::Identify, Stage::Train, Stage::Export}) {
      INFO("stage " << adp::cli::stage_name(st));
      if (static_cast<int>(st) < static_cast<int>(ch.stage)) CHECK(hash(c, st) == hash(base, st));
      else CHECK(hash(c, st) != hash(base, st));
    }
  }
}

TEST_CASE("train.critic_weight_floor reaches the trainer: 1 by default and 0.1 in example1-g095", "[unit]") {
  const std::string configs = test_support::env("ADP_SOURCE_DIR") + "/configs/";
  const adp::cli::Config plain = adp::cli::load_config(configs + "example1.toml");
  const adp::cli::Config g095 = adp::cli::load_config(configs + "example1-g095.toml");
  CHECK(plain.critic_weight_floor == 1.0);
  CHECK(adp::cli::hdp_options(plain).critic_weight_floor == 1.0);
  CHECK(g095.critic_weight_floor == 0.1);
  CHECK(adp::cli::hdp_options(g095).critic_weight_floor == 0.1);
}

TEST_CASE("every output carries its provenance", "[sil][needs:chain]") {
  const adp::cli::Config c = adp::cli::load_config((chain() / "small.toml").string());
  const std::string exported = adp::files::hex64(hash(c, Stage::Export));
  CHECK_THAT(read_text(chain() / "log.csv"), StartsWith("# adp collect: config example1, settings " + exported));
  CHECK_THAT(read_text(chain() / "params_example1.hpp"),
             StartsWith("// Generated by `adp export` from config 'example1' (settings " + exported + ")"));
  const json id = json::parse(read_text(chain() / "identified.json"));
  CHECK(id.at("provenance").at("made_by") == "adp identify");
  CHECK(id.at("provenance").at("config") == "example1");
  CHECK(id.at("provenance").at("settings_hash") == adp::files::hex64(hash(c, Stage::Identify)));
  CHECK(id.at("provenance").at("settings").at("networks.model_hidden") == "12");
  const json tr = json::parse(read_text(chain() / "trained.json"));
  CHECK(tr.at("provenance").at("made_by") == "adp train");
  CHECK(tr.at("provenance").at("settings_hash") == adp::files::hex64(hash(c, Stage::Train)));
  const adp::blobio::Decoded d = adp::blobio::read(bytes_of(chain() / "params.bin"));
  CHECK(d.provenance.config == "example1");
  CHECK(d.provenance.settings_hash == hash(c, Stage::Export));
  Sandbox s("reports");
  const Result r = sil_with(s, (chain() / "small.toml").string(), {"--csv", "t.csv", "--json", "s.json"});
  REQUIRE(r.code == 0);
  CHECK_THAT(read_text(s / "t.csv"), StartsWith("# adp sil: config example1, settings " + exported));
  CHECK(json::parse(read_text(s / "s.json")).at("provenance").at("made_by") == "adp sil");
}

TEST_CASE("the firmware loads a blob whatever its provenance holds and the CRC covers it", "[unit][needs:chain]") {
  std::vector<std::uint8_t> b = bytes_of(chain() / "params.bin");
  const std::size_t at = b.size() - 4 - adp::blob::kProvenanceBytes;
  for (std::size_t k = 0; k < adp::blob::kProvenanceBytes; ++k) b[at + k] = static_cast<std::uint8_t>(0xA5 ^ k);
  static adp::Params<adp::PaperShape> p;
  CHECK(adp::blob::load(b.data(), b.size(), p) == adp::blob::Status::BadCrc);
  reseal(b);
  CHECK(adp::blob::load(b.data(), b.size(), p) == adp::blob::Status::Ok);
}

TEST_CASE("an older blob is refused naming both versions", "[sil][needs:chain]") {
  Sandbox s("older");
  std::vector<std::uint8_t> b = bytes_of(chain() / "params.bin");
  b[4] = 2;
  b[5] = 0;
  reseal(b);
  write_bytes(s / "old.bin", b);
  const Result r = run_adp(s, {"sil", "--config", (chain() / "small.toml").string(), "--params", "old.bin"});
  INFO("stderr: " << r.err);
  CHECK(r.code == 1);
  CHECK(line_count(r.err) == 1);
  CHECK_THAT(r.err, Contains("format version 2, this build reads version " + std::to_string(adp::blob::kVersion)));
}

TEST_CASE("a blob from other settings is refused naming both configs", "[sil][needs:chain]") {
  Sandbox s("other");
  std::string t = edit(small_config_text(), "name = \"example1\"", "name = \"heavier\"");
  write_text(s / "heavier.toml", edit(t, "Q = [[1.0, 0.0], [0.0, 1.0]]", "Q = [[5.0, 0.0], [0.0, 1.0]]"));
  const Result r = sil_with(s, "heavier.toml", {"--json", "s.json"});
  INFO("stderr: " << r.err);
  CHECK(r.code == 1);
  CHECK(line_count(r.err) == 1);
  CHECK_THAT(r.err, Contains("exported from config 'example1'") && Contains("config 'heavier'"));
  CHECK_THAT(r.err, Contains("--force"));
  CHECK(!fs::exists(s / "s.json"));
}

TEST_CASE("with force a blob from other settings runs with one warning", "[sil][needs:chain]") {
  Sandbox s("forced");
  write_text(s / "heavier.toml",
             edit(small_config_text(), "Q = [[1.0, 0.0], [0.0, 1.0]]", "Q = [[5.0, 0.0], [0.0, 1.0]]"));
  const Result r = sil_with(s, "heavier.toml", {"--force"});
  INFO("stderr: " << r.err);
  CHECK(r.code == 0);
  CHECK(line_count(r.err) == 1);
  CHECK_THAT(r.err, StartsWith("adp: warning:") && Contains("used anyway (--force)"));
}

TEST_CASE("a drifted dead-zone runs the same blob", "[sil][needs:chain]") {
  Sandbox s("drift");
  write_text(s / "drift.toml", edit(small_config_text(), "dead_zone = [{ preset = \"paper-linear\" }]",
                                    "dead_zone = [{ preset = \"paper-linear\", b_r = 0.13 }]"));
  const Result r = sil_with(s, "drift.toml");
  INFO("stderr: " << r.err);
  CHECK(r.code == 0);
  CHECK(r.err.empty());
}

TEST_CASE("an identification from other settings is refused naming the setting", "[sil][needs:chain]") {
  Sandbox s("idother");
  write_text(s / "wide.toml", edit(small_config_text(), "model_hidden = 12", "model_hidden = 10"));
  const Result r = run_adp(s, {"train", "--config", "wide.toml", "--log", (chain() / "log.csv").string(),
                               "--identified", (chain() / "identified.json").string(), "--out", "t.json"});
  INFO("stderr: " << r.err);
  CHECK(r.code == 1);
  CHECK(line_count(r.err) == 1);
  CHECK_THAT(r.err, Contains("networks.model_hidden 12 there, 10 here"));
  CHECK_THAT(r.err, Contains("config 'example1'"));
  CHECK(!fs::exists(s / "t.json"));
}

TEST_CASE("another stage's artifact is refused naming what it is and force does not take it", "[sil][needs:chain]") {
  Sandbox s("otherstage");
  for (const bool force : {false, true}) {
    std::vector<std::string> args{"export",
                                  "--config",
                                  (chain() / "small.toml").string(),
                                  "--identified",
                                  (chain() / "trained.json").string(),
                                  "--trained",
                                  (chain() / "trained.json").string(),
                                  "--out",
                                  "p.bin"};
    if (force) args.push_back("--force");
    const Result r = run_adp(s, args);
    INFO("stderr: " << r.err);
    CHECK(r.code == 1);
    CHECK(line_count(r.err) == 1);
    CHECK_THAT(r.err, Contains("trained.json is not an identification (the identified.json of adp identify)") &&
                          Contains("(provenance stage 'training')"));
    CHECK(!fs::exists(s / "p.bin"));
  }
  const Result t = run_adp(s, {"export", "--config", (chain() / "small.toml").string(), "--identified",
                               (chain() / "identified.json").string(), "--trained",
                               (chain() / "identified.json").string(), "--out", "p.bin"});
  INFO("stderr: " << t.err);
  CHECK(t.code == 1);
  CHECK_THAT(t.err, Contains("identified.json is not a training result (the trained.json of adp train)") &&
                        Contains("(provenance stage 'identification')"));
}

TEST_CASE("an artifact without provenance is refused and force takes it with a warning", "[sil][needs:chain]") {
  Sandbox s("noprov");
  json tr = json::parse(read_text(chain() / "trained.json"));
  tr.erase("provenance");
  write_text(s / "trained.json", tr.dump());
  const std::vector<std::string> args{"export",
                                      "--config",
                                      (chain() / "small.toml").string(),
                                      "--identified",
                                      (chain() / "identified.json").string(),
                                      "--trained",
                                      "trained.json",
                                      "--out",
                                      "p.bin"};
  const Result r = run_adp(s, args);
  INFO("stderr: " << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Contains("trained.json has no provenance record"));
  std::vector<std::string> forced = args;
  forced.push_back("--force");
  const Result f = run_adp(s, forced);
  INFO("stderr: " << f.err);
  CHECK(f.code == 0);
  CHECK(line_count(f.err) == 1);
  CHECK_THAT(f.err, StartsWith("adp: warning:"));
  CHECK(read_text(s / "p.bin") == read_text(chain() / "params.bin"));
}

TEST_CASE("a log's fingerprint is of its content not of its file's bytes", "[unit][needs:chain]") {
  Sandbox s("fingerprint");
  const adp::cli::Config c = adp::cli::load_config((chain() / "small.toml").string());
  const std::string text = read_text(chain() / "log.csv");
  const std::string ours = adp::cli::log_fingerprint(adp::cli::read_log(c, (chain() / "log.csv").string()));
  // CRLF line ends and a comment of the user's: the same log.
  std::string crlf;
  for (const char ch : text) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  write_text(s / "crlf.csv", "# copied from the bench PC\n" + crlf);
  CHECK(adp::cli::log_fingerprint(adp::cli::read_log(c, (s / "crlf.csv").string())) == ours);
  // One reading changed in its fourth character (-1.4 -> -1.5 or so): another log.
  const std::size_t line = text.find('\n', text.find("\nx1") + 1) + 1;
  const std::size_t digit = text.find(',', line) + 4;
  std::string changed = text;
  changed[digit] = changed[digit] == '1' ? '2' : '1';
  REQUIRE(changed != text);
  write_text(s / "changed.csv", changed);
  CHECK(adp::cli::log_fingerprint(adp::cli::read_log(c, (s / "changed.csv").string())) != ours);
  // What identify records is what train computes.
  const json id = json::parse(read_text(chain() / "identified.json"));
  CHECK(id.at("data_log").at("fingerprint") == ours);
  const json tr = json::parse(read_text(chain() / "trained.json"));
  CHECK(tr.at("provenance").at("identification") == adp::cli::artifact_fingerprint(id));
}

TEST_CASE("train refuses an identification of another log naming both and force takes it", "[sil][needs:chain]") {
  Sandbox s("otherlog");
  const std::string config = (chain() / "small.toml").string();
  REQUIRE(run_adp(s, {"collect", "--config", config, "--seed", "9", "--out", "other.csv"}).code == 0);
  check_refused_then_forced(s,
                            {"train", "--config", config, "--log", "other.csv", "--identified",
                             (chain() / "identified.json").string(), "--out", "t.json"},
                            "t.json",
                            {"identified.json was identified from another data log (1500 transitions of 'log.csv'",
                             "than other.csv (1500 transitions", "identify other.csv again", "--force"});
}

TEST_CASE("export refuses a training on another identification and force takes it", "[sil][needs:chain]") {
  Sandbox s("otherid");
  const std::string config = (chain() / "small.toml").string();
  REQUIRE(run_adp(s, {"collect", "--config", config, "--seed", "9", "--out", "other.csv"}).code == 0);
  REQUIRE(run_adp(s, {"identify", "--config", config, "--log", "other.csv", "--out", "other.json"}).code == 0);
  check_refused_then_forced(s,
                            {"export", "--config", config, "--identified", "other.json", "--trained",
                             (chain() / "trained.json").string(), "--out", "p.bin"},
                            "p.bin",
                            {"trained.json was trained on another identification", "than other.json",
                             "train again on other.json"});
}

TEST_CASE("an identification's identity does not hang on how its log's path was typed", "[sil][needs:chain]") {
  Sandbox s("typed");
  const std::string config = (chain() / "small.toml").string();
  write_text(s / "log.csv", read_text(chain() / "log.csv"));
  REQUIRE(run_adp(s, {"identify", "--config", config, "--log", "./log.csv", "--out", "dot.json"}).code == 0);
  const json dot = json::parse(read_text(s / "dot.json"));
  const json chained = json::parse(read_text(chain() / "identified.json"));
  CHECK(dot.at("data_log").at("path") != chained.at("data_log").at("path"));
  CHECK(adp::cli::artifact_fingerprint(dot) == adp::cli::artifact_fingerprint(chained));
  const Result e = run_adp(s, {"export", "--config", config, "--identified", "dot.json", "--trained",
                               (chain() / "trained.json").string(), "--out", "p.bin"});
  INFO("stderr: " << e.err);
  CHECK(e.code == 0);
  CHECK(e.err.empty());
}

TEST_CASE("a fingerprint field of another form is refused not taken as absent", "[sil][needs:chain]") {
  Sandbox s("badfingerprint");
  const std::string config = (chain() / "small.toml").string();
  for (const json& bad : {json(12345), json(nullptr), json::object(), json(""), json("not hex digits!")}) {
    json id = json::parse(read_text(chain() / "identified.json"));
    id.at("data_log")["fingerprint"] = bad;
    write_text(s / "identified.json", id.dump());
    CHECK_THAT(refused(s, {"train", "--config", config, "--log", (chain() / "log.csv").string(), "--identified",
                           "identified.json", "--out", "t.json"}),
               Contains("data_log.fingerprint") && Contains("must be 16 hex digits"));
    json tr = json::parse(read_text(chain() / "trained.json"));
    tr.at("provenance")["identification"] = bad;
    write_text(s / "trained.json", tr.dump());
    CHECK_THAT(refused(s, {"export", "--config", config, "--identified", (chain() / "identified.json").string(),
                           "--trained", "trained.json", "--out", "p.bin"}),
               Contains("provenance.identification") && Contains("must be 16 hex digits"));
  }
  // With --force: a warning, and the file used without the field.
  const Result f = run_adp(s, {"export", "--config", config, "--identified", (chain() / "identified.json").string(),
                               "--trained", "trained.json", "--out", "p.bin", "--force"});
  INFO("stderr: " << f.err);
  CHECK(f.code == 0);
  CHECK(line_count(f.err) == 1);
  CHECK_THAT(f.err, StartsWith("adp: warning: trained.json: provenance.identification: must be 16 hex digits") &&
                        Contains("used without it (--force)"));
}

TEST_CASE("artifacts of an older adp that record no log or identification are taken as before", "[sil][needs:chain]") {
  Sandbox s("nofingerprint");
  json id = json::parse(read_text(chain() / "identified.json"));
  id.at("data_log").erase("fingerprint");
  write_text(s / "identified.json", id.dump());
  json tr = json::parse(read_text(chain() / "trained.json"));
  tr.at("provenance").erase("identification");
  write_text(s / "trained.json", tr.dump());
  const std::string config = (chain() / "small.toml").string();
  const Result t = run_adp(s, {"train", "--config", config, "--log", (chain() / "log.csv").string(), "--identified",
                               "identified.json", "--out", "t.json"});
  INFO("stderr: " << t.err);
  CHECK(t.code == 0);
  CHECK(t.err.empty());
  const Result e = run_adp(s, {"export", "--config", config, "--identified", (chain() / "identified.json").string(),
                               "--trained", "trained.json", "--out", "p.bin"});
  INFO("stderr: " << e.err);
  CHECK(e.code == 0);
  CHECK(e.err.empty());
}
