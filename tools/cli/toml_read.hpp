// Strict reading of the CLI's TOML inputs (scenario configs, fault
// schedules), one set of rules for both: every error is one line
// "file:line: message" naming the key; a key nobody read is unknown; where a
// number is meant it must be finite (inf and nan are refused, naming the
// key); integers are exact and range-checked.
#pragma once

#include <Eigen/Dense>
#include <set>
#include <string>
#include <toml++/toml.h>
#include <vector>

namespace adp::cli::toml_read {

// Throws std::runtime_error "file:line: msg" (the line of node, if known).
[[noreturn]] void fail(const std::string& file, const toml::node* node, const std::string& msg);

// Parses TOML text; malformed text throws "file:line: malformed TOML: ...".
toml::table parse(const std::string& text, const std::string& file);
// Reads (a regular file within input_limits().config, resources.hpp) and
// parses a file; one that cannot be read throws naming <what> and the path.
toml::table parse_file(const std::string& path, const std::string& what);

// One value, named `key` in errors.
double number(const std::string& file, const toml::node& n, const std::string& key);  // finite
long long integer(const std::string& file, const toml::node& n, const std::string& key, long long lo, long long hi);
// A number array of `expected` entries (any length if expected < 0), each finite.
Eigen::VectorXd vector(const std::string& file, const toml::node& n, const std::string& key, int expected);

// A table whose keys must all be read: finish() refuses anything left over.
// Keys are named in errors qualified by the table's own name ("cost.gamma").
class Table {
 public:
  Table(const std::string& file, const toml::table& t, std::string where);

  const toml::node* find(const std::string& key);
  const toml::node* need(const std::string& key);  // missing: an error
  std::string qualified(const std::string& key) const;

  double number(const std::string& key, const toml::node* n) const;
  double get_number(const std::string& key, double fallback);
  double need_number(const std::string& key);
  long long integer(const std::string& key, const toml::node* n, long long lo, long long hi) const;
  long long get_integer(const std::string& key, long long fallback, long long lo, long long hi);
  int get_int(const std::string& key, int fallback, int lo, int hi);
  bool get_bool(const std::string& key, bool fallback);
  // One of `allowed` (any string if empty).
  std::string string(const std::string& key, const toml::node* n, const std::set<std::string>& allowed) const;
  std::string get_string(const std::string& key, const std::string& fallback, const std::set<std::string>& allowed);
  // An array of strings, each one of `allowed` (any if empty), no repeats.
  std::vector<std::string> get_strings(const std::string& key, const std::set<std::string>& allowed);
  Eigen::VectorXd vector(const std::string& key, const toml::node* n, int expected) const;
  Eigen::VectorXd need_vector(const std::string& key, int expected);
  Eigen::MatrixXd need_matrix(const std::string& key, int rows, int cols);
  // A sub-table (an empty one if absent and not required).
  Table sub(const std::string& key, bool required);
  void finish() const;
  const std::string& file() const { return file_; }
  const toml::table& raw() const { return t_; }

 private:
  std::string file_;
  const toml::table& t_;
  std::string where_;
  std::set<std::string> used_;
};

}  // namespace adp::cli::toml_read
