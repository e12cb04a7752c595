#include "toml_read.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "adp/files/files.hpp"
#include "adp/format.hpp"
#include "resources.hpp"
#include "text.hpp"

namespace adp::cli::toml_read {

void fail(const std::string& file, const toml::node* node, const std::string& msg) {
  std::ostringstream os;
  os << file;
  if (node != nullptr && node->source().begin.line > 0) os << ":" << node->source().begin.line;
  os << ": " << msg;
  // A range the value misses: the value too, as written.
  if (node != nullptr && msg.find(" must be ") != std::string::npos) {
    if (const auto* f = node->as_floating_point()) os << " (it is " << exact_text(f->get()) << ")";
    else if (const auto* i = node->as_integer()) os << " (it is " << i->get() << ")";
    else if (const auto* t = node->as_string()) os << " (it is '" << printable(t->get(), 40) << "')";
  }
  throw std::runtime_error(os.str());
}

toml::table parse(const std::string& text, const std::string& file) {
  try {
    return toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << file << ":" << e.source().begin.line << ": malformed TOML: " << printable(e.description());
    throw std::runtime_error(os.str());
  }
}

toml::table parse_file(const std::string& path, const std::string& what) {
  return parse(files::read_file(path, input_limits().config, what, input_limit_hint()), path);
}

double number(const std::string& file, const toml::node& n, const std::string& key) {
  const auto v = n.value<double>();
  if (!v || !std::isfinite(*v)) fail(file, &n, "'" + key + "' must be a finite number");
  return *v;
}

long long integer(const std::string& file, const toml::node& n, const std::string& key, long long lo, long long hi) {
  const auto v = n.value_exact<std::int64_t>();
  if (!v) fail(file, &n, "'" + key + "' must be an integer");
  if (*v < lo || *v > hi)
    fail(file, &n,
         "'" + key + "' = " + std::to_string(*v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) +
             "]");
  return *v;
}

Eigen::VectorXd vector(const std::string& file, const toml::node& n, const std::string& key, int expected) {
  const toml::array* a = n.as_array();
  if (a == nullptr) fail(file, &n, "'" + key + "' must be an array of numbers");
  if (expected >= 0 && static_cast<int>(a->size()) != expected)
    fail(file, &n, "'" + key + "' has " + std::to_string(a->size()) + " entries, expected " + std::to_string(expected));
  Eigen::VectorXd v(static_cast<Eigen::Index>(a->size()));
  for (std::size_t i = 0; i < a->size(); ++i) {
    const auto x = (*a)[i].value<double>();
    if (!x || !std::isfinite(*x)) fail(file, &(*a)[i], "'" + key + "' entries must be finite numbers");
    v(static_cast<Eigen::Index>(i)) = *x;
  }
  return v;
}

Table::Table(const std::string& file, const toml::table& t, std::string where)
    : file_(file), t_(t), where_(std::move(where)) {}

const toml::node* Table::find(const std::string& key) {
  used_.insert(key);
  return t_.get(key);
}

const toml::node* Table::need(const std::string& key) {
  const toml::node* n = find(key);
  if (n == nullptr) fail(file_, &t_, "missing key '" + qualified(key) + "'");
  return n;
}

std::string Table::qualified(const std::string& key) const { return where_.empty() ? key : where_ + "." + key; }

double Table::number(const std::string& key, const toml::node* n) const {
  return toml_read::number(file_, *n, qualified(key));
}

double Table::get_number(const std::string& key, double fallback) {
  const toml::node* n = find(key);
  return n == nullptr ? fallback : number(key, n);
}

double Table::need_number(const std::string& key) { return number(key, need(key)); }

long long Table::integer(const std::string& key, const toml::node* n, long long lo, long long hi) const {
  return toml_read::integer(file_, *n, qualified(key), lo, hi);
}

long long Table::get_integer(const std::string& key, long long fallback, long long lo, long long hi) {
  const toml::node* n = find(key);
  return n == nullptr ? fallback : integer(key, n, lo, hi);
}

int Table::get_int(const std::string& key, int fallback, int lo, int hi) {
  return static_cast<int>(get_integer(key, fallback, lo, hi));
}

bool Table::get_bool(const std::string& key, bool fallback) {
  const toml::node* n = find(key);
  if (n == nullptr) return fallback;
  const auto v = n->value_exact<bool>();
  if (!v) fail(file_, n, "'" + qualified(key) + "' must be true or false");
  return *v;
}

std::string Table::string(const std::string& key, const toml::node* n, const std::set<std::string>& allowed) const {
  const auto v = n->value_exact<std::string>();
  if (!v) fail(file_, n, "'" + qualified(key) + "' must be a string");
  if (!allowed.empty() && allowed.count(*v) == 0) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    fail(file_, n, "'" + qualified(key) + "' = '" + *v + "' is not one of: " + list);
  }
  return *v;
}

std::string Table::get_string(const std::string& key, const std::string& fallback,
                              const std::set<std::string>& allowed) {
  const toml::node* n = find(key);
  return n == nullptr ? fallback : string(key, n, allowed);
}

std::vector<std::string> Table::get_strings(const std::string& key, const std::set<std::string>& allowed) {
  const toml::node* n = find(key);
  if (n == nullptr) return {};
  const toml::array* a = n->as_array();
  if (a == nullptr) fail(file_, n, "'" + qualified(key) + "' must be an array of strings");
  std::vector<std::string> out;
  for (const auto& e : *a) {
    std::string s = string(key, &e, allowed);
    if (std::find(out.begin(), out.end(), s) != out.end())
      fail(file_, &e, "'" + qualified(key) + "' lists '" + s + "' twice");
    out.push_back(std::move(s));
  }
  return out;
}

Eigen::VectorXd Table::vector(const std::string& key, const toml::node* n, int expected) const {
  return toml_read::vector(file_, *n, qualified(key), expected);
}

Eigen::VectorXd Table::need_vector(const std::string& key, int expected) { return vector(key, need(key), expected); }

Eigen::MatrixXd Table::need_matrix(const std::string& key, int rows, int cols) {
  const toml::node* n = need(key);
  const toml::array* a = n->as_array();
  if (a == nullptr || static_cast<int>(a->size()) != rows)
    fail(file_, n,
         "'" + qualified(key) + "' must be a " + std::to_string(rows) + "x" + std::to_string(cols) +
             " array of arrays");
  Eigen::MatrixXd M(rows, cols);
  for (int r = 0; r < rows; ++r) M.row(r) = vector(key, &(*a)[static_cast<std::size_t>(r)], cols).transpose();
  return M;
}

Table Table::sub(const std::string& key, bool required) {
  const toml::node* n = required ? need(key) : find(key);
  static const toml::table empty;
  if (n == nullptr) return Table(file_, empty, qualified(key));
  const toml::table* t = n->as_table();
  if (t == nullptr) fail(file_, n, "'" + qualified(key) + "' must be a table");
  return Table(file_, *t, qualified(key));
}

void Table::finish() const {
  for (const auto& [k, v] : t_)
    if (used_.count(std::string(k.str())) == 0)
      fail(file_, &v, "unknown key '" + qualified(std::string(k.str())) + "'");
}

}  // namespace adp::cli::toml_read
