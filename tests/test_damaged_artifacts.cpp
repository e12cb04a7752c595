// labels: per-case
// Damaged artifacts never crash: identified.json, trained.json and the
// reports are read through one checked layer (tools/cli/json_in.hpp), so a
// missing key, a wrong type, a short array, a size out of range or a
// non-finite number is one error naming the file and the key, and malformed
// JSON names its line and column without echoing raw bytes.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "artifacts.hpp"
#include "blob_io.hpp"
#include "config.hpp"
#include "pipeline.hpp"
#include "support/adp_process.hpp"
#include "support/refusal.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using nlohmann::json;
using namespace test_support;

namespace {

const adp::cli::Config& config() {
  static const adp::cli::Config c = adp::cli::load_config((chain() / "small.toml").string());
  return c;
}

json chain_json(const char* name) { return json::parse(read_text(chain() / name)); }

// Every place in j: the JSON pointer of each object member, each array, and
// the first element of each array.
void places(const json& j, const json::json_pointer& at, std::vector<json::json_pointer>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      out.push_back(at / k);
      places(v, at / k, out);
    }
  } else if (j.is_array() && !j.empty()) {
    out.push_back(at / 0);
    places(j[0], at / 0, out);
  }
}

// The last object key on the way to p ("b_l_bracket" for /dead_zone/0/b_l_bracket/0).
std::string key_of(const json::json_pointer& p) {
  std::string s = p.to_string(), key;
  std::size_t from = 0;
  while (true) {
    const auto slash = s.find('/', from);
    const std::string part = s.substr(from, slash == std::string::npos ? std::string::npos : slash - from);
    if (!part.empty() && part.find_first_not_of("0123456789") != std::string::npos) key = part;
    if (slash == std::string::npos) break;
    from = slash + 1;
  }
  return key;
}

// Each damage of each place of `good` is read back by `read`: the result is
// either a success or a std::runtime_error naming the file and the key.
void damage_everywhere(const json& good, const std::string& file, const std::function<void(const json&)>& read) {
  std::vector<json::json_pointer> all;
  places(good, json::json_pointer(), all);
  REQUIRE(all.size() > 20);
  const std::vector<std::pair<const char*, std::function<void(json&, const json::json_pointer&)>>> damages{
      {"removed",
       [](json& j, const json::json_pointer& p) {
         json& parent = j[p.parent_pointer()];
         if (parent.is_object()) parent.erase(p.back());
         else parent.clear();
       }},
      {"a string", [](json& j, const json::json_pointer& p) { j[p] = "x"; }},
      {"null", [](json& j, const json::json_pointer& p) { j[p] = nullptr; }},
      {"an empty array", [](json& j, const json::json_pointer& p) { j[p] = json::array(); }},
      {"a huge number", [](json& j, const json::json_pointer& p) { j[p] = 1e300; }},
      {"a negative integer", [](json& j, const json::json_pointer& p) { j[p] = -1; }},
      {"a huge integer", [](json& j, const json::json_pointer& p) { j[p] = 4000000000000000000LL; }},
  };
  int errors = 0;
  for (const auto& p : all)
    for (const auto& [what, damage] : damages) {
      json bad = good;
      damage(bad, p);
      INFO(p.to_string() << " " << what);
      try {
        read(bad);
      } catch (const std::runtime_error& e) {
        ++errors;
        const std::string msg = e.what();
        CHECK_THAT(msg, StartsWith(file + ": "));
        const std::string key = key_of(p);
        if (!key.empty() && msg.find(key) == std::string::npos)
          FAIL_CHECK("the error does not name " << key << ": " << msg);
      }
    }
  CHECK(errors > static_cast<int>(all.size()));  // most damage is caught
}

void damage_file(const Sandbox& s, const char* name, const std::function<void(json&)>& damage) {
  json j = chain_json(name);
  damage(j);
  write_text(s / name, j.dump(1));
}

Result export_in(const Sandbox& s) {
  return run_adp(s, {"export", "--config", (chain() / "small.toml").string(), "--identified", "identified.json",
                     "--trained", "trained.json", "--out", "params.bin"});
}

void check_refused(const Result& r, const std::vector<std::string>& mentions) {
  INFO("stderr: " << r.err);
  CHECK(r.code == 1);
  CHECK(r.signal == 0);
  CHECK(line_count(r.err) == 1);
  CHECK_THAT(r.err, StartsWith("adp: error:"));
  for (const std::string& m : mentions) CHECK_THAT(r.err, Contains(m));
}

}  // namespace

TEST_CASE("an empty b_l_bracket is one error naming the file and the key", "[sil][needs:chain]") {
  Sandbox s("empty");
  damage_file(s, "identified.json", [](json& j) { j["dead_zone"][0]["b_l_bracket"] = json::array(); });
  fs::copy_file(chain() / "trained.json", s / "trained.json");
  fs::copy_file(chain() / "log.csv", s / "log.csv");
  check_refused(export_in(s), {"identified.json: dead_zone[0].b_l_bracket: expected 2 numbers, found 0"});
  check_refused(run_adp(s, {"train", "--config", (chain() / "small.toml").string(), "--log", "log.csv", "--identified",
                            "identified.json", "--out", "t.json"}),
                {"identified.json: dead_zone[0].b_l_bracket"});
  CHECK(!fs::exists(s / "params.bin"));
  CHECK(!fs::exists(s / "t.json"));
}

TEST_CASE("a one-element b_l_bracket is one error naming the file and the key", "[sil][needs:chain]") {
  Sandbox s("one");
  damage_file(s, "identified.json", [](json& j) { j["dead_zone"][0]["b_l_bracket"] = json::array({-0.1}); });
  fs::copy_file(chain() / "trained.json", s / "trained.json");
  check_refused(export_in(s), {"identified.json: dead_zone[0].b_l_bracket: expected 2 numbers, found 1"});
}

TEST_CASE("a table cut short is one error naming it", "[sil][needs:chain]") {
  Sandbox s("table");
  damage_file(s, "identified.json", [](json& j) { j["dead_zone"][0]["table"]["w_neg"].erase(3); });
  fs::copy_file(chain() / "trained.json", s / "trained.json");
  check_refused(export_in(s), {"dead_zone[0].table.w_neg: expected 97 numbers, found 96"});
  // The first table cut short is the one named, against networks.lut_points.
  damage_file(s, "identified.json", [](json& j) {
    json& v = j["dead_zone"][0]["table"]["v_pos"];
    v.erase(v.begin() + 3, v.end());
  });
  check_refused(export_in(s), {"dead_zone[0].table.v_pos: expected 97 numbers, found 3"});
}

TEST_CASE("trained networks with a missing history are one error", "[sil][needs:chain]") {
  Sandbox s("history");
  fs::copy_file(chain() / "identified.json", s / "identified.json");
  damage_file(s, "trained.json", [](json& j) { j.erase("history"); });
  check_refused(export_in(s), {"trained.json: history: missing"});
}

TEST_CASE("malformed JSON names its line and column and echoes no raw bytes", "[sil][needs:chain]") {
  Sandbox s("malformed");
  write_text(s / "identified.json", "{\n  \"dead_zone\": [\x01\x02\xff\xfe garbage\n");
  fs::copy_file(chain() / "trained.json", s / "trained.json");
  const Result r = export_in(s);
  check_refused(r, {"identified.json:2:", "malformed JSON"});
  for (std::size_t i = 0; i + 1 < r.err.size(); ++i) {
    const auto c = static_cast<unsigned char>(r.err[i]);
    INFO("byte " << i << " of stderr is " << static_cast<int>(c));
    CHECK((c >= 0x20 && c < 0x7F));
  }
}

TEST_CASE("a number beyond double's range is malformed JSON at its line and column", "[sil][needs:chain]") {
  Sandbox s("overflow");
  write_text(s / "identified.json", "{\n  \"dead_zone\": [1e400]\n}\n");
  fs::copy_file(chain() / "trained.json", s / "trained.json");
  check_refused(export_in(s), {"identified.json:2:17: malformed JSON (number overflow parsing '1e400')"});
}

TEST_CASE("a blob cut short or with a flipped byte is refused with the reason", "[sil][needs:chain]") {
  Sandbox s("blob");
  const std::string blob = read_text(chain() / "params.bin");
  write_text(s / "short.bin", blob.substr(0, blob.size() - 9));
  std::string flipped = blob;
  flipped[200] = static_cast<char>(flipped[200] ^ 0x40);
  write_text(s / "flipped.bin", flipped);
  check_refused(run_adp(s, {"sil", "--config", (chain() / "small.toml").string(), "--params", "short.bin"}),
                {"short.bin", "length"});
  check_refused(run_adp(s, {"sil", "--config", (chain() / "small.toml").string(), "--params", "flipped.bin"}),
                {"flipped.bin", "CRC"});
}

TEST_CASE("a network size out of range is refused before it is allocated", "[unit][needs:chain]") {
  json j = chain_json("identified.json");
  j["model"]["network"]["hidden"] = 1000000000;
  CHECK_THROWS_WITH(adp::cli::identified_from_json(adp::cli::JsonIn(j, "identified.json"), config()),
                    Contains("identified.json: model.network.hidden: 1000000000 is outside [1, 4096]"));
}

TEST_CASE("an identification for another plant is refused naming the dimensions", "[unit][needs:chain]") {
  const adp::cli::Config three = adp::cli::load_config((source_dir() / "configs" / "cubic3.toml").string());
  const json j = chain_json("identified.json");
  CHECK_THROWS_WITH(adp::cli::identified_from_json(adp::cli::JsonIn(j, "identified.json"), three),
                    Contains("the config's plant (n=3 m=1)"));
}

TEST_CASE("every damage to identified.json is an error naming the key or harmless", "[unit][needs:chain]") {
  damage_everywhere(chain_json("identified.json"), "identified.json", [](const json& j) {
    const adp::cli::IdentifyResult id =
        adp::cli::identified_from_json(adp::cli::JsonIn(j, "identified.json"), config());
    // What was accepted can be used: the functions the trainer calls.
    const auto p = adp::cli::hdp_problem(id.identification);
    Eigen::VectorXd x = Eigen::VectorXd::Constant(2, 0.5), u = Eigen::VectorXd::Constant(1, 0.3);
    Eigen::MatrixXd dfdu;
    (void)p.model(x, u, &dfdu);
    (void)p.dead_zone[0](0.5);
    (void)p.inverse[0](0.2);
    (void)p.inverse[0](-0.2);
  });
}

TEST_CASE("every damage to trained.json is an error naming the key or harmless", "[unit][needs:chain]") {
  damage_everywhere(chain_json("trained.json"), "trained.json", [](const json& j) {
    const adp::hdp::Result r = adp::cli::hdp_from_json(adp::cli::JsonIn(j, "trained.json"), config());
    (void)r.value(config().x0, adp::cli::hdp_options(config()));
    (void)r.policy(config().x0, adp::cli::hdp_options(config()));
  });
}

TEST_CASE("a blob edited after export and sealed again is refused naming the section", "[sil][needs:chain]") {
  Sandbox s("resealed");
  const std::string text = read_text(chain() / "params.bin");
  const adp::blobio::Decoded d = adp::blobio::read(std::vector<std::uint8_t>(text.begin(), text.end()));
  const auto resealed = [&](adp::blob::Section id, std::size_t at, float value, const std::string& name) {
    adp::blobio::Sections sec = d.sections;
    adp::blobio::at(sec, id)[at] = value;
    const std::vector<std::uint8_t> b = adp::blobio::write(d.dims, sec, d.provenance);  // a CRC of its own
    write_text(s / name, std::string(b.begin(), b.end()));
    return (s / name).string();
  };
  const std::string cfg = (chain() / "small.toml").string();
  const std::string wide = resealed(adp::blob::Section::EnvelopeMin, 0, -1e38f, "wide.bin");
  CHECK_THAT(refused(s, {"sil", "--config", cfg, "--params", wide, "--json", "a.json"}),
             Contains("wide.bin: its envelope_min differs from what config 'example1' exports") &&
                 Contains("edited after export?"));
  const std::string on = resealed(adp::blob::Section::Adaptation, adp::kAdaptEnabled, 1.0f, "on.bin");
  CHECK_THAT(refused(s, {"faults", "--config", cfg, "--params", on, "--json", "b.json"}),
             Contains("on.bin: its adaptation settings differ"));
  // --force takes it as it is; the exported blob itself passes.
  CHECK(run_adp(s, {"sil", "--config", cfg, "--params", wide, "--json", "c.json", "--force"}).code == 0);
  CHECK(run_adp(s, {"sil", "--config", cfg, "--params", (chain() / "params.bin").string(), "--json", "d.json"}).code ==
        0);
}

TEST_CASE("an inverse table that runs backwards is refused naming the key", "[unit][needs:chain]") {
  json j = chain_json("identified.json");
  json& v = j["dead_zone"][0]["table"]["v_pos"];
  std::reverse(v.begin(), v.end());
  CHECK_THROWS_WITH(adp::cli::identified_from_json(adp::cli::JsonIn(j, "identified.json"), config()),
                    Contains("identified.json: dead_zone[0].table.v_pos: must rise strictly (entry 1)"));
}

TEST_CASE("an export the firmware would refuse names the section and its source", "[sil][needs:chain]") {
  Sandbox s("export-culprit");
  json j = chain_json("identified.json");
  j["model"]["network"]["params"][0] = 1e300;  // a double, but no float
  write_text(s / "identified.json", j.dump());
  fs::copy_file(chain() / "trained.json", s / "trained.json");
  check_refused(export_in(s), {"exported blob would be refused by the firmware: non-finite number",
                               "section model_w1, entry 0", "from the identification (--identified)"});
  CHECK(!fs::exists(s / "params.bin"));
}
