// The one checked way to read a JSON artifact (identified.json, trained.json,
// reports, manifests): every value is fetched through a JsonIn, which knows
// the file and the key path it stands for, so a missing key, a wrong type, a
// wrong array length or a non-finite number is one error naming both,
//   identified.json: dead_zone[0].b_l_bracket: expected 2 numbers, found 1
// as the config reader's errors name the line.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace adp::cli {

using nlohmann::json;

class JsonIn {
 public:
  JsonIn(const json& j, std::string file, std::string where = "");

  // A required member of an object, an element of an array.
  JsonIn operator[](const std::string& key) const;
  JsonIn operator[](std::size_t i) const;
  bool has(const std::string& key) const;
  bool is_null() const { return j_->is_null(); }

  // The number of elements of an array (fails on anything else), in [lo, hi].
  std::size_t size(std::size_t lo = 0, std::size_t hi = 100000000) const;
  double number() const;                      // finite
  double number(double lo, double hi) const;  // finite, in [lo, hi]
  long long integer(long long lo, long long hi) const;
  int integer_int(int lo, int hi) const { return static_cast<int>(integer(lo, hi)); }
  bool boolean() const;
  std::string string() const;
  // An array of finite numbers; `count` of them unless count < 0.
  Eigen::VectorXd vector(Eigen::Index count = -1) const;

  const json& raw() const { return *j_; }
  const std::string& file() const { return file_; }
  // "dead_zone[0].b_l_bracket", or "the top level".
  std::string where() const;
  [[noreturn]] void fail(const std::string& what) const;

 private:
  const json* j_;
  std::string file_, where_;
};

// The parsed JSON of the file path (at most limit bytes, see files::read_file),
// an error naming the file and the line and column where the text is malformed.
json read_json_file(const std::string& path, std::uint64_t limit, const std::string& what);

// JSON text as the tools write it: two-space indent, a final newline, and
// invalid UTF-8 in strings (a path in another encoding) replaced, never a throw.
std::string json_text(const json& j);
// The same on one line, no newline: for a summary printed after the outputs
// are committed, which must not fail then.
std::string json_line(const json& j);

}  // namespace adp::cli
