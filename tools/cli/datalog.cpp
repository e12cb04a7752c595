#include "datalog.hpp"

#include "adp/files/files.hpp"
#include "adp/format.hpp"
#include "text.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

namespace adp::cli {

namespace {

// Examples of skipped rows kept for the report and the refusal.
constexpr std::size_t kSkippedExamples = 3;
// A t step above this multiple of the log's median step is a gap.
constexpr double kGapFactor = 1.5;

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

// Fields of one line: separated by `sep`, each trimmed; a field in double
// quotes may hold the separator ("" is a literal quote).
std::vector<std::string> split_fields(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        cur += ch;
      }
    } else if (ch == '"' && trim(cur).empty()) {
      quoted = was_quoted = true;
      cur.clear();
    } else if (ch == sep) {
      out.push_back(was_quoted ? cur : trim(cur));
      cur.clear();
      was_quoted = false;
    } else {
      cur += ch;
    }
  }
  out.push_back(was_quoted ? cur : trim(cur));
  return out;
}

bool parse_finite(const std::string& text, double& out) {
  if (text.empty()) return false;
  const char* p = text.c_str();
  char* end = nullptr;
  errno = 0;
  out = std::strtod(p, &end);
  // ERANGE with a result that is not huge is an underflow (1e-320): a
  // finite number, read as the nearest double.
  if (end == p || !std::isfinite(out) || (errno == ERANGE && std::abs(out) > 1.0)) return false;
  // The whole field: strtod stops at an embedded NUL, which is not the end.
  const char* last = p + text.size();
  while (end < last && (*end == ' ' || *end == '\t')) ++end;
  return end == last;
}

// x<i>, v<j>, u<j>, x<i>_next: the reserved names; returns the kind and the
// 1-based index, or kind 0.
struct Reserved {
  char kind = 0;  // 'x', 'v', 'u', 'n' (x_next)
  int index = 0;
};

Reserved reserved(const std::string& name) {
  Reserved r;
  if (name.size() < 2) return r;
  const char k = name[0];
  if (k != 'x' && k != 'v' && k != 'u') return r;
  std::size_t i = 1;
  if (name[i] == '0') return r;
  long idx = 0;
  while (i < name.size() && name[i] >= '0' && name[i] <= '9' && idx < 100000) idx = idx * 10 + (name[i++] - '0');
  if (i == 1 || idx >= 100000) return r;
  if (i == name.size()) {
    r.kind = k;
    r.index = static_cast<int>(idx);
  } else if (k == 'x' && name.compare(i, std::string::npos, "_next") == 0) {
    r.kind = 'n';
    r.index = static_cast<int>(idx);
  }
  return r;
}

std::string range_text(char kind, const std::vector<int>& have) {
  if (have.empty()) return std::string("no ") + kind + " column";
  const std::string base = kind == 'n' ? "x" : std::string(1, kind);
  const std::string tail = kind == 'n' ? "_next" : "";
  constexpr std::size_t kShown = 8;
  std::string s;
  for (std::size_t i = 0; i < have.size() && i < kShown; ++i)
    s += (i ? "," : "") + base + std::to_string(have[i]) + tail;
  if (have.size() > kShown) s += ",... (" + std::to_string(have.size()) + " in all)";
  // Indices below the largest that no column has: x1,x3 lacks x2.
  std::string gaps;
  int shown = 0;
  for (int i = 1; i < have.back() && shown < 3; ++i)
    if (!std::binary_search(have.begin(), have.end(), i))
      gaps += (shown++ ? ", " : "") + base + std::to_string(i) + tail;
  return gaps.empty() ? s : s + " without " + gaps;
}

struct Row {
  int line;
  std::vector<double> x, v, u, xn;
  std::string episode;
  double t = 0;
  bool after_skip = false;  // a skipped row lies between this row and the last good one
};

}  // namespace

std::string datalog_header(int n, int m) {
  std::string h;
  auto add = [&](const std::string& s) { h += (h.empty() ? "" : ",") + s; };
  for (int i = 1; i <= n; ++i) add("x" + std::to_string(i));
  for (int j = 1; j <= m; ++j) add("v" + std::to_string(j));
  for (int j = 1; j <= m; ++j) add("u" + std::to_string(j));
  for (int i = 1; i <= n; ++i) add("x" + std::to_string(i) + "_next");
  return h;
}

DataLog read_datalog(const std::string& path, int n, int m, int min_rows, double max_bad_share,
                     const ReadingBounds& bounds) {
  if ((bounds.min.size() != 0 && (bounds.min.size() != n || bounds.max.size() != n)) ||
      (bounds.command_min.size() != 0 && (bounds.command_min.size() != m || bounds.command_max.size() != m)))
    throw std::invalid_argument("read_datalog: reading bounds of another dimension");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open data log");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t pos = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  int lineno = 0;
  const auto next_line = [&](std::string& line) {
    if (pos >= text.size()) return false;
    // A line ends in LF, CRLF or a CR alone (old spreadsheet exports).
    const std::size_t end = text.find_first_of("\r\n", pos);
    line = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    pos = end == std::string::npos                                              ? text.size()
          : text[end] == '\r' && end + 1 < text.size() && text[end + 1] == '\n' ? end + 2
                                                                                : end + 1;
    ++lineno;
    return true;
  };
  const auto skippable = [](const std::string& line) {
    const std::string t = trim(line);
    return t.empty() || t[0] == '#';
  };

  // The header: the first line that is neither blank nor a comment.
  std::string line;
  bool have_header = false;
  while (next_line(line))
    if (!skippable(line)) {
      have_header = true;
      break;
    }
  if (!have_header) throw std::runtime_error(path + ": empty data log (no header line)");
  if (line.find('\0') != std::string::npos)
    throw std::runtime_error(path + ":" + std::to_string(lineno) + ": not a text file");
  const char sep = line.find(',') != std::string::npos    ? ','
                   : line.find(';') != std::string::npos  ? ';'
                   : line.find('\t') != std::string::npos ? '\t'
                                                          : ',';
  const int header_line = lineno;
  const std::vector<std::string> names = split_fields(line, sep);
  const std::string where = path + ":" + std::to_string(header_line) + ": ";
  std::map<std::string, std::size_t> seen;
  for (std::size_t c = 0; c < names.size(); ++c) {
    if (names[c].empty()) continue;
    const auto it = seen.find(names[c]);
    if (it != seen.end())
      throw std::runtime_error(where + "column '" + printable(names[c]) + "' is named twice (columns " +
                               std::to_string(it->second + 1) + " and " + std::to_string(c + 1) + ")");
    seen.emplace(names[c], c);
  }
  // Where each needed column is.
  std::vector<long> cx(static_cast<std::size_t>(n), -1), cv(static_cast<std::size_t>(m), -1),
      cu(static_cast<std::size_t>(m), -1), cn(static_cast<std::size_t>(n), -1);
  std::map<char, std::vector<int>> have;
  long c_episode = -1, c_t = -1;
  DataLog log;
  log.n = n;
  log.m = m;
  DataLogInfo& info = log.info;
  info.path = path;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string& nm = names[c];
    const Reserved r = reserved(nm);
    if (r.kind != 0) {
      have[r.kind].push_back(r.index);
      const int limit = (r.kind == 'x' || r.kind == 'n') ? n : m;
      if (r.index <= limit) {
        std::vector<long>& cols = r.kind == 'x' ? cx : r.kind == 'v' ? cv : r.kind == 'u' ? cu : cn;
        cols[static_cast<std::size_t>(r.index - 1)] = static_cast<long>(c);
      }
    } else if (nm == "episode") {
      c_episode = static_cast<long>(c);
    } else if (nm == "t") {
      c_t = static_cast<long>(c);
    } else {
      info.ignored_columns.push_back(nm.empty() ? "(unnamed column " + std::to_string(c + 1) + ")" : nm);
    }
  }
  for (auto& [k, v] : have) std::sort(v.begin(), v.end());
  const auto count_of = [&](char k) { return have.count(k) ? static_cast<int>(have[k].size()) : 0; };
  const auto max_of = [&](char k) { return have.count(k) ? have[k].back() : 0; };
  // Dimensions: the log's own, from its x and v/u columns, against the config's.
  const int log_n = std::max(max_of('x'), max_of('n')), log_m = std::max(max_of('v'), max_of('u'));
  if (log_n != n || log_m != m) {
    // Names are case-sensitive: X1 or V1 is no column of the log's.
    std::string cased;
    for (const std::string& nm : names) {
      std::string lower = nm;
      for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      if (lower != nm && reserved(lower).kind != 0) {
        cased =
            " (column names are case-sensitive: '" + printable(nm, 20) + "' would be '" + printable(lower, 20) + "')";
        break;
      }
    }
    throw std::runtime_error(where + "the data log has n=" + std::to_string(log_n) + " m=" + std::to_string(log_m) +
                             " (columns " + range_text('x', have['x']) + "; " + range_text('v', have['v']) + "; " +
                             range_text('u', have['u']) + "), the config's plant n=" + std::to_string(n) +
                             " m=" + std::to_string(m) + cased);
  }
  const auto missing = [&](const std::vector<long>& cols, const std::string& base, const std::string& tail) {
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] < 0)
        throw std::runtime_error(where + "no column '" + base + std::to_string(i + 1) + tail + "' (the header has " +
                                 std::to_string(names.size()) + " columns: '" + printable(line, 200) + "'; expected " +
                                 datalog_header(n, m) + " or the same without the _next columns)");
  };
  missing(cx, "x", "");
  missing(cv, "v", "");
  missing(cu, "u", "");
  const int n_next = count_of('n');
  const bool per_tick = n_next == 0;
  if (!per_tick) missing(cn, "x", "_next");
  info.layout = per_tick ? "per_tick" : "transitions";
  info.run_columns = c_episode >= 0 && c_t >= 0 ? "episode, t" : c_episode >= 0 ? "episode" : c_t >= 0 ? "t" : "none";

  // Rows.
  std::vector<Row> rows;
  bool skipped_since_last = false;
  const auto skip = [&](const std::string& why) {
    ++info.skipped;
    if (info.skipped_examples.size() < kSkippedExamples)
      info.skipped_examples.push_back("line " + std::to_string(lineno) + ": " + why);
    skipped_since_last = true;
  };
  while (next_line(line)) {
    if (skippable(line)) continue;
    const std::vector<std::string> f = split_fields(line, sep);
    // The header again (logs joined end to end): the same columns start a
    // new run; other columns are refused, since the rows after it would be
    // read in the first header's order.
    if (f == names) {
      skipped_since_last = true;
      continue;
    }
    if (std::count_if(f.begin(), f.end(), [](const std::string& s) { return reserved(s).kind != 0; }) >= 2)
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": a header with other columns than line " +
                               std::to_string(header_line) +
                               "'s (logs joined end to end?): give each its own file, or the same header");
    ++info.rows;
    if (f.size() != names.size()) {
      skip(std::to_string(f.size()) + " fields, the header has " + std::to_string(names.size()));
      continue;
    }
    Row r;
    r.line = lineno;
    bool ok = true;
    const auto get = [&](const std::vector<long>& cols, std::vector<double>& out) {
      out.resize(cols.size());
      for (std::size_t i = 0; i < cols.size() && ok; ++i) {
        const std::size_t c = static_cast<std::size_t>(cols[i]);
        if (!parse_finite(f[c], out[i])) {
          const bool decimal_comma = sep != ',' && f[c].find(',') != std::string::npos;
          skip("field " + std::to_string(c + 1) + " ('" + printable(names[c]) + "') is " +
               (f[c].empty() ? std::string("missing") : "'" + printable(f[c], 40) + "', not a finite number") +
               (decimal_comma ? " (a decimal comma? numbers are read with a point)" : ""));
          ok = false;
        }
      }
    };
    // A reading outside the bounds, after its fields parsed.
    const auto inside = [&](const std::vector<long>& cols, const std::vector<double>& x, const Eigen::VectorXd& lo,
                            const Eigen::VectorXd& hi, const std::string& range) {
      for (std::size_t i = 0; i < cols.size() && ok && lo.size() != 0; ++i) {
        const auto k = static_cast<Eigen::Index>(i);
        if (!(x[i] >= lo(k) && x[i] <= hi(k))) {
          const std::size_t c = static_cast<std::size_t>(cols[i]);
          skip("field " + std::to_string(c + 1) + " ('" + printable(names[c]) + "') is " + exact_text(x[i]) +
               ", outside " + range + " [" + exact_text(lo(k)) + ", " + exact_text(hi(k)) + "]");
          ok = false;
        }
      }
    };
    get(cx, r.x);
    get(cv, r.v);
    get(cu, r.u);
    if (!per_tick) get(cn, r.xn);
    inside(cx, r.x, bounds.min, bounds.max, bounds.name);
    if (!per_tick) inside(cn, r.xn, bounds.min, bounds.max, bounds.name);
    inside(cv, r.v, bounds.command_min, bounds.command_max, bounds.command_name);
    if (ok && c_episode >= 0) {
      r.episode = f[static_cast<std::size_t>(c_episode)];
      if (r.episode.empty()) {
        skip("field " + std::to_string(c_episode + 1) + " ('episode') is missing");
        ok = false;
      } else if (std::any_of(r.episode.begin(), r.episode.end(),
                             [](char ch) { return static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f; })) {
        // A control byte (a NUL of a damaged file) in an id a logger wrote
        // as text: a damaged field, not a new episode.
        skip("field " + std::to_string(c_episode + 1) + " ('episode') is '" + printable(r.episode, 40) +
             "', which holds a control character");
        ok = false;
      }
    }
    if (ok && c_t >= 0 && !parse_finite(f[static_cast<std::size_t>(c_t)], r.t)) {
      skip("field " + std::to_string(c_t + 1) + " ('t') is not a finite number");
      ok = false;
    }
    if (!ok) continue;
    r.after_skip = skipped_since_last;
    skipped_since_last = false;
    rows.push_back(std::move(r));
  }
  if (info.rows > 0 && static_cast<double>(info.skipped) > max_bad_share * static_cast<double>(info.rows)) {
    std::string ex;
    for (const auto& e : info.skipped_examples) ex += (ex.empty() ? "" : "; ") + e;
    char share[32];
    // One more decimal where one would round to the limit itself (5.0%).
    const double pct = 100.0 * static_cast<double>(info.skipped) / static_cast<double>(info.rows);
    std::snprintf(share, sizeof share,
                  std::round(pct * 10) == std::round(100 * max_bad_share * 10) ? "%.3f%%" : "%.1f%%", pct);
    throw std::runtime_error(
        path + ": " + std::to_string(info.skipped) + " of " + std::to_string(info.rows) + " data rows (" + share +
        ") have a missing or non-finite field" +
        (bounds.min.size() != 0 ? " or a reading outside " + bounds.name : std::string()) +
        (bounds.command_min.size() != 0 ? " or a command outside " + bounds.command_name : std::string()) +
        ", at most " + std::to_string(static_cast<int>(std::lround(100 * max_bad_share))) + "% may (" + ex + ")");
  }

  // Breaks between consecutive good rows: a skipped row, a new episode, a
  // t that does not rise or leaps.
  double median_step = std::numeric_limits<double>::infinity();
  if (c_t >= 0) {
    std::vector<double> steps;
    for (std::size_t i = 1; i < rows.size(); ++i) {
      const double d = rows[i].t - rows[i - 1].t;
      if (d > 0 && (c_episode < 0 || rows[i].episode == rows[i - 1].episode)) steps.push_back(d);
    }
    if (!steps.empty()) {
      std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
      median_step = steps[steps.size() / 2];
    }
  }
  const auto breaks_before = [&](std::size_t i) {
    if (i == 0) return true;
    if (rows[i].after_skip) return true;
    if (c_episode >= 0 && rows[i].episode != rows[i - 1].episode) return true;
    if (c_t >= 0) {
      const double d = rows[i].t - rows[i - 1].t;
      if (!(d > 0) || d > kGapFactor * median_step) return true;
    }
    return false;
  };
  const bool marked = c_episode >= 0 || c_t >= 0;
  // Pairs of consecutive rows of one episode (no row skipped between) whose
  // t does not rise: each is a break, which a t that never rises (a constant,
  // or a countdown) makes of every pair.
  if (c_t >= 0)
    for (std::size_t i = 1; i < rows.size(); ++i) {
      if (rows[i].after_skip || (c_episode >= 0 && rows[i].episode != rows[i - 1].episode)) continue;
      ++info.t_pairs;
      info.t_not_rising += !(rows[i].t - rows[i - 1].t > 0) ? 1 : 0;
    }
  const std::string t_text = info.t_pairs > 0 && 2 * info.t_not_rising >= info.t_pairs
                                 ? "; t does not rise from one row to the next in " +
                                       std::to_string(info.t_not_rising) + " of " + std::to_string(info.t_pairs) +
                                       " pairs of rows, and each is a break between runs (within a run, t "
                                       "must rise from row to row)"
                                 : "";

  std::vector<std::size_t> from_row;  // per transition: its (first) row
  std::vector<Eigen::Index> run;
  std::vector<char> chained;
  Eigen::Index current = -1;
  if (per_tick) {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (breaks_before(i)) {
        ++current;
        continue;  // the first row of a run starts no transition backwards
      }
      from_row.push_back(i - 1);
      run.push_back(current);
    }
  } else {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const bool linked = i > 0 && !rows[i].after_skip && rows[i].x == rows[i - 1].xn;
      if (marked ? breaks_before(i) : !linked) ++current;
      from_row.push_back(i);
      run.push_back(current);
    }
  }
  const Eigen::Index T = static_cast<Eigen::Index>(from_row.size());
  if (T < min_rows)
    throw std::runtime_error(path + ": " + std::to_string(T) + " transitions" +
                             (per_tick ? " (per-tick rows, consecutive within a run)" : "") + ", at least " +
                             std::to_string(min_rows) + " needed" + (per_tick ? t_text : std::string()));
  log.X.resize(n, T);
  log.V.resize(m, T);
  log.U.resize(m, T);
  log.Xnext.resize(n, T);
  for (Eigen::Index k = 0; k < T; ++k) {
    const Row& r = rows[from_row[static_cast<std::size_t>(k)]];
    log.line.push_back(r.line);
    for (int i = 0; i < n; ++i) log.X(i, k) = r.x[static_cast<std::size_t>(i)];
    for (int j = 0; j < m; ++j) {
      log.V(j, k) = r.v[static_cast<std::size_t>(j)];
      log.U(j, k) = r.u[static_cast<std::size_t>(j)];
    }
    const std::vector<double>& xn = per_tick ? rows[from_row[static_cast<std::size_t>(k)] + 1].x : r.xn;
    for (int i = 0; i < n; ++i) log.Xnext(i, k) = xn[static_cast<std::size_t>(i)];
  }
  chained.assign(static_cast<std::size_t>(T), 0);
  for (Eigen::Index k = 0; k + 1 < T; ++k) {
    const std::size_t a = static_cast<std::size_t>(k), b = a + 1;
    if (run[a] != run[b]) continue;
    chained[a] = static_cast<char>(per_tick || log.Xnext.col(k) == log.X.col(k + 1));
    info.chained += chained[a];
  }
  // Runs numbered from 0 in file order (a per-tick run's first row starts no transition).
  Eigen::Index renum = 0, previous = run.empty() ? 0 : run.front();
  for (Eigen::Index& r : run) {
    if (r != previous) {
      ++renum;
      previous = r;
    }
    r = renum;
  }
  info.runs = run.empty() ? 0 : renum + 1;
  log.run = std::move(run);
  log.chained = std::move(chained);
  return log;
}

std::string datalog_csv(const DataLog& log, const std::string& comment, bool per_tick) {
  std::string s;
  s.reserve(comment.size() +
            static_cast<std::size_t>(log.size()) * static_cast<std::size_t>(2 * (log.n + log.m) + 1) * 24);
  char buf[40];
  bool first = true;
  auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, "%s%.17g", first ? "" : ",", v);
    s += buf;
    first = false;
  };
  auto put_episode = [&](Eigen::Index run) { s += "," + std::to_string(run) + "\n"; };
  if (!per_tick) {
    s = comment + datalog_header(log.n, log.m) + ",episode\n";
    for (Eigen::Index k = 0; k < log.size(); ++k) {
      first = true;
      for (int i = 0; i < log.n; ++i) put(log.X(i, k));
      for (int j = 0; j < log.m; ++j) put(log.V(j, k));
      for (int j = 0; j < log.m; ++j) put(log.U(j, k));
      for (int i = 0; i < log.n; ++i) put(log.Xnext(i, k));
      put_episode(log.run_of(k));
    }
  } else {
    std::string h;
    for (int i = 1; i <= log.n; ++i) h += "x" + std::to_string(i) + ",";
    for (int j = 1; j <= log.m; ++j) h += "v" + std::to_string(j) + ",";
    for (int j = 1; j <= log.m; ++j) h += "u" + std::to_string(j) + ",";
    s = comment + h + "episode\n";
    for (Eigen::Index k = 0; k < log.size(); ++k) {
      first = true;
      for (int i = 0; i < log.n; ++i) put(log.X(i, k));
      for (int j = 0; j < log.m; ++j) put(log.V(j, k));
      for (int j = 0; j < log.m; ++j) put(log.U(j, k));
      put_episode(log.run_of(k));
    }
  }
  return s;
}

DataLog subsample(const DataLog& log, Eigen::Index max_rows) {
  const Eigen::Index N = log.size();
  if (max_rows <= 0 || N <= max_rows) return log;
  DataLog out;
  out.n = log.n;
  out.m = log.m;
  out.X.resize(log.n, max_rows);
  out.V.resize(log.m, max_rows);
  out.U.resize(log.m, max_rows);
  out.Xnext.resize(log.n, max_rows);
  for (Eigen::Index i = 0; i < max_rows; ++i) {
    const Eigen::Index k = i * N / max_rows;
    out.X.col(i) = log.X.col(k);
    out.V.col(i) = log.V.col(k);
    out.U.col(i) = log.U.col(k);
    out.Xnext.col(i) = log.Xnext.col(k);
    if (!log.run.empty()) out.run.push_back(log.run[static_cast<std::size_t>(k)]);
    if (!log.line.empty()) out.line.push_back(log.line[static_cast<std::size_t>(k)]);
  }
  // A kept transition stays chained to the next kept one only where that is
  // the transition right after it in the log.
  if (!log.chained.empty()) {
    out.chained.assign(static_cast<std::size_t>(max_rows), 0);
    for (Eigen::Index i = 0; i + 1 < max_rows; ++i) {
      const Eigen::Index k = i * N / max_rows, k1 = (i + 1) * N / max_rows;
      out.chained[static_cast<std::size_t>(i)] =
          static_cast<char>(k1 == k + 1 && log.chained[static_cast<std::size_t>(k)] != 0);
    }
  }
  out.info = log.info;
  return out;
}

std::string log_fingerprint(const DataLog& log) {
  std::uint64_t h = files::fnv1a64("adp log 1\n");
  const auto add = [&h](const void* p, std::size_t bytes) {
    h = files::fnv1a64(std::string_view(static_cast<const char*>(p), bytes), h);
  };
  const std::int64_t dims[3] = {log.n, log.m, static_cast<std::int64_t>(log.size())};
  add(dims, sizeof dims);
  for (Eigen::Index k = 0; k < log.size(); ++k) {
    // -0.0 and 0.0 read the same, and so hash the same.
    const auto column = [&](const Eigen::MatrixXd& M) {
      for (Eigen::Index i = 0; i < M.rows(); ++i) {
        const double v = M(i, k) == 0.0 ? 0.0 : M(i, k);
        add(&v, sizeof v);
      }
    };
    column(log.X);
    column(log.V);
    column(log.U);
    column(log.Xnext);
    const auto run = static_cast<std::int64_t>(log.run_of(k));
    add(&run, sizeof run);
  }
  return files::hex64(h);
}

}  // namespace adp::cli
