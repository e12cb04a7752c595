#include "json_in.hpp"

#include <cmath>
#include <stdexcept>

#include "adp/files/files.hpp"
#include "adp/format.hpp"
#include "resources.hpp"
#include "text.hpp"

namespace adp::cli {

namespace {

const char* type_name(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::string: return "a string";
    case json::value_t::boolean: return "true or false";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return "a number";
    default: return "something else";
  }
}

std::string num(double v) { return number_text(v); }

}  // namespace

JsonIn::JsonIn(const json& j, std::string file, std::string where)
    : j_(&j), file_(std::move(file)), where_(std::move(where)) {}

std::string JsonIn::where() const { return where_.empty() ? std::string("the top level") : where_; }

void JsonIn::fail(const std::string& what) const { throw std::runtime_error(file_ + ": " + where() + ": " + what); }

bool JsonIn::has(const std::string& key) const { return j_->is_object() && j_->contains(key); }

JsonIn JsonIn::operator[](const std::string& key) const {
  if (!j_->is_object()) fail(std::string("expected an object, found ") + type_name(*j_));
  const auto it = j_->find(key);
  const std::string path = where_.empty() ? key : where_ + "." + key;
  if (it == j_->end()) JsonIn(*j_, file_, path).fail("missing");
  return JsonIn(*it, file_, path);
}

JsonIn JsonIn::operator[](std::size_t i) const {
  if (!j_->is_array()) fail(std::string("expected an array, found ") + type_name(*j_));
  if (i >= j_->size()) fail("has " + std::to_string(j_->size()) + " entries, no entry " + std::to_string(i));
  return JsonIn((*j_)[i], file_, where_ + "[" + std::to_string(i) + "]");
}

std::size_t JsonIn::size(std::size_t lo, std::size_t hi) const {
  if (!j_->is_array()) fail(std::string("expected an array, found ") + type_name(*j_));
  const std::size_t n = j_->size();
  if (n < lo || n > hi)
    fail("has " + std::to_string(n) + " entries, expected " +
         (lo == hi ? std::to_string(lo) : std::to_string(lo) + " to " + std::to_string(hi)));
  return n;
}

double JsonIn::number() const {
  if (!j_->is_number()) fail(std::string("expected a number, found ") + type_name(*j_));
  const double v = j_->get<double>();
  if (!std::isfinite(v)) fail("expected a finite number");
  return v;
}

double JsonIn::number(double lo, double hi) const {
  const double v = number();
  if (!(v >= lo && v <= hi)) fail(num(v) + " is outside [" + num(lo) + ", " + num(hi) + "]");
  return v;
}

long long JsonIn::integer(long long lo, long long hi) const {
  if (!j_->is_number_integer()) fail(std::string("expected an integer, found ") + type_name(*j_));
  long long v = 0;
  if (j_->is_number_unsigned()) {
    const auto u = j_->get<unsigned long long>();
    if (u > static_cast<unsigned long long>(hi)) fail(std::to_string(u) + " is more than " + std::to_string(hi));
    v = static_cast<long long>(u);
  } else {
    v = j_->get<long long>();
  }
  if (v < lo || v > hi)
    fail(std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

bool JsonIn::boolean() const {
  if (!j_->is_boolean()) fail(std::string("expected true or false, found ") + type_name(*j_));
  return j_->get<bool>();
}

std::string JsonIn::string() const {
  if (!j_->is_string()) fail(std::string("expected a string, found ") + type_name(*j_));
  return j_->get<std::string>();
}

Eigen::VectorXd JsonIn::vector(Eigen::Index count) const {
  if (!j_->is_array()) fail(std::string("expected an array of numbers, found ") + type_name(*j_));
  const auto n = static_cast<Eigen::Index>(j_->size());
  if (count >= 0 && n != count)
    fail("expected " + std::to_string(count) + " number" + (count == 1 ? "" : "s") + ", found " + std::to_string(n));
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = (*this)[static_cast<std::size_t>(i)].number();
  return v;
}

json read_json_file(const std::string& path, std::uint64_t limit, const std::string& what) {
  const std::string text = files::read_file(path, limit, what, input_limit_hint());
  // ":line:col" of byte `at`.
  const auto line_col = [&](std::size_t at) {
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i < at; ++i) {
      if (text[i] == '\n') ++line, col = 1;
      else ++col;
    }
    return ":" + std::to_string(line) + ":" + std::to_string(col);
  };
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // Line and column of the byte where parsing stopped; the library's own
    // text may quote raw input, so only its reason is kept, made printable.
    const std::size_t at = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    std::string reason = e.what();
    const auto colon = reason.find(": ", reason.find("column"));
    if (colon != std::string::npos) reason = reason.substr(colon + 2);
    const auto last = reason.find("; last read");
    if (last != std::string::npos) reason = reason.substr(0, last);
    throw std::runtime_error(path + line_col(at) + ": malformed JSON (" + printable(reason) + ")");
  } catch (const json::out_of_range& e) {
    // A number beyond double's range ("number overflow parsing '1e400'"):
    // the library gives no position, so the token it quotes is looked up.
    std::string reason = e.what();
    const auto tag = reason.find("] ");
    if (tag != std::string::npos) reason = reason.substr(tag + 2);
    std::string where;
    const auto q0 = reason.find('\''), q1 = reason.rfind('\'');
    if (q0 != std::string::npos && q1 > q0 + 1) {
      const std::size_t at = text.find(reason.substr(q0 + 1, q1 - q0 - 1));
      if (at != std::string::npos) where = line_col(at);
    }
    throw std::runtime_error(path + where + ": malformed JSON (" + printable(reason) + ")");
  }
}

std::string json_text(const json& j) { return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n"; }

std::string json_line(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

}  // namespace adp::cli
