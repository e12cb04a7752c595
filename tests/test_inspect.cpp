// labels: unit
// adp inspect: a blob's header and every section, by the firmware's layout
// (adp/blob_layout.hpp), as JSON for scripts (docs/blob-format.md) and as a
// table; a damaged blob is refused and the blob is never its output.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "adp/blob_layout.hpp"
#include "blob_io.hpp"
#include "inspect.hpp"
#include "support/files.hpp"
#include "support/reference_params.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using test_support::quote;
using test_support::read_text;
using test_support::write_text;

namespace {

template <class S>
std::vector<std::uint8_t> blob_of(std::uint64_t seed, const adp::blobio::Provenance& provenance = {}) {
  const auto p = adp::test::reference_params<S>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, seed);
  return adp::blobio::write(S::dims(), adp::blobio::sections_of(p), provenance);
}

struct Run {
  int code = -1;
  std::string out, err;
};

struct Scratch {
  fs::path dir = fs::temp_directory_path() / ("adp-inspect-" + std::to_string(::getpid()));
  Scratch() {
    fs::remove_all(dir);
    fs::create_directories(dir / "work");
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  // `adp <args>` in dir/work, its output captured beside it.
  Run adp(const std::string& args) const {
    const fs::path bin = fs::path(test_support::env("ADP_BUILD_DIR")) / "tools" / "adp";
    const std::string cmd = "cd " + quote((dir / "work").string()) + " && " + quote(bin.string()) + " " + args + " > " +
                            quote((dir / "stdout").string()) + " 2> " + quote((dir / "stderr").string());
    const int status = std::system(cmd.c_str());
    return Run{WIFEXITED(status) ? WEXITSTATUS(status) : 128, read_text(dir / "stdout"), read_text(dir / "stderr")};
  }
  fs::path operator/(const std::string& name) const { return dir / "work" / name; }
};

}  // namespace

TEST_CASE("inspect: every section in blob order, with its offset, shape and exact values") {
  const auto bytes = blob_of<adp::PaperShape>(7);
  const adp::blobio::Decoded dec = adp::blobio::read(bytes);
  const json j = adp::cli::inspect_blob(bytes);
  CHECK(j.at("magic") == "ADPZ");
  CHECK(j.at("version").get<int>() == adp::blob::kVersion);
  CHECK(j.at("header_bytes").get<std::size_t>() == adp::blob::kHeaderBytes);
  CHECK(j.at("total_bytes").get<std::size_t>() == bytes.size());
  CHECK(j.at("validation") == "ok");
  const json& d = j.at("dims");
  CHECK(d.at("n_states") == 2);
  CHECK(d.at("m_inputs") == 1);
  CHECK(d.at("action_hidden") == 8);
  CHECK(d.at("critic_hidden") == 8);
  CHECK(d.at("model_hidden") == 12);
  CHECK(d.at("lut_points") == adp::PaperShape::lut_points);

  const json& sections = j.at("sections");
  REQUIRE(sections.size() == adp::blob::kSectionCount);
  std::size_t offset = adp::blob::kHeaderBytes;
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const json& s = sections[i];
    const auto id = static_cast<adp::blob::Section>(i);
    INFO("section " << i << " " << s.at("name").get<std::string>());
    CHECK(s.at("name") == adp::blobio::section_name(id));
    CHECK(s.at("index").get<std::size_t>() == i);
    CHECK(s.at("offset").get<std::size_t>() == offset);
    std::size_t product = 1;
    for (const json& e : s.at("shape")) product *= e.get<std::size_t>();
    CHECK(product == adp::blob::section_size(id, dec.dims));
    CHECK(s.at("count").get<std::size_t>() == product);
    REQUIRE(s.at("values").size() == dec.sections[i].size());
    bool exact = true;
    for (std::size_t k = 0; k < dec.sections[i].size(); ++k)
      exact = exact && static_cast<float>(s["values"][k].get<double>()) == dec.sections[i][k];
    CHECK(exact);
    offset += 4 * product;
  }
  CHECK(offset + adp::blob::kProvenanceBytes + adp::blob::kCrcBytes == bytes.size());
  // Weight matrices are outputs x inputs, tables inputs x nodes.
  CHECK(sections[static_cast<std::size_t>(adp::blob::Section::ActionW1)].at("shape") == json::array({8, 2}));
  CHECK(sections[static_cast<std::size_t>(adp::blob::Section::ModelW1)].at("shape") == json::array({12, 3}));
  CHECK(sections[static_cast<std::size_t>(adp::blob::Section::LutVPos)].at("shape") ==
        json::array({1, adp::PaperShape::lut_points}));
  CHECK(sections[static_cast<std::size_t>(adp::blob::Section::Gamma)].at("shape") == json::array({1}));
}

TEST_CASE("inspect: a shape the host tools do not compile is shown without the firmware's verdict") {
  using Odd = adp::Shape<2, 1, 4, 4, 4, 9>;
  const json j = adp::cli::inspect_blob(blob_of<Odd>(3));
  CHECK(j.at("validation").is_null());
  CHECK(j.at("dims").at("lut_points") == 9);
  CHECK(j.at("sections")[static_cast<std::size_t>(adp::blob::Section::LutWNeg)].at("count") == 9);
}

TEST_CASE("inspect: the verb writes JSON, prints it or a table, and refuses what it cannot read") {
  const auto bytes = blob_of<adp::PaperShape>(7);
  const std::string bin(bytes.begin(), bytes.end());
  Scratch t;
  write_text(t / "params.bin", bin);

  const Run r = t.adp("inspect params.bin --json inspect.json");
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  json j = json::parse(read_text(t / "inspect.json"));
  CHECK(j.at("provenance").at("made_by") == "adp inspect");  // so a later inspect may replace it
  j.erase("provenance");
  CHECK(j == adp::cli::inspect_blob(bytes));
  const Run out = t.adp("inspect params.bin --json");
  REQUIRE(out.code == 0);
  CHECK(json::parse(out.out) == j);
  CHECK(t.adp("inspect params.bin --json inspect.json").code == 0);
  const Run text = t.adp("inspect params.bin");
  REQUIRE(text.code == 0);
  CHECK(text.out.find("ADPZ version " + std::to_string(adp::blob::kVersion)) != std::string::npos);
  CHECK(text.out.find("critic_out_offset") != std::string::npos);

  // One line on stderr and a non-zero exit; the blob is untouched.
  auto refused = [&](const std::string& args, const std::string& mention) {
    INFO("adp " << args);
    const Run e = t.adp(args);
    CHECK(e.code != 0);
    CHECK(e.err.rfind("adp: error:", 0) == 0);
    CHECK(std::count(e.err.begin(), e.err.end(), '\n') == 1);
    CHECK(e.err.find(mention) != std::string::npos);
  };
  std::string bad = bin;
  bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 0x08);
  write_text(t / "bad.bin", bad);
  refused("inspect bad.bin --json bad.json", "CRC mismatch");
  CHECK(!fs::exists(t / "bad.json"));
  refused("inspect params.bin --json params.bin", "is also the input");
  CHECK(read_text(t / "params.bin") == bin);
  refused("inspect missing.bin", "missing.bin");

  // A file adp did not make is replaced only with --force, which the error names.
  write_text(t / "mine.json", "mine\n");
  refused("inspect params.bin --json mine.json", "--force");
  CHECK(read_text(t / "mine.json") == "mine\n");
  REQUIRE(t.adp("inspect params.bin --json mine.json --force").code == 0);
  CHECK(json::parse(read_text(t / "mine.json")).at("provenance").at("made_by") == "adp inspect");

  // A config name in another encoding (a byte that is not UTF-8), which the
  // firmware accepts: printed with the byte replaced, as the file gets it.
  const auto named = blob_of<adp::PaperShape>(7, {0, "lat\xe9n"});
  write_text(t / "named.bin", std::string(named.begin(), named.end()));
  const Run printed = t.adp("inspect named.bin --json");
  INFO("stderr: " << printed.err);
  REQUIRE(printed.code == 0);
  CHECK(json::parse(printed.out).at("exported_from").at("config") == "lat\xef\xbf\xbdn");
}
