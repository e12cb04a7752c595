// The input/output data log (the design's data-log contract): a CSV whose
// columns are found by name, in any order, extra columns ignored:
//
//   x1..xn, v1..vm, u1..um, x1_next..xn_next   transition rows, or
//   x1..xn, v1..vm, u1..um                     per-tick rows (a device's telemetry),
//
// the commands v, the actuator outputs u and, for transition rows, the
// state one tick later. An optional `episode` column (any text) and an
// optional `t` column (time, rising) cut the log into runs: a new episode,
// a t that does not rise or jumps by more than 1.5 times the log's usual
// step, or a skipped row starts a new run, and no transition is built
// across a break. Per-tick rows give transitions from consecutive rows of
// a run. Transition rows without either column form runs where each row's
// x_next is the next row's x (a logger that writes the same reading
// twice); otherwise every row is its own run of one transition.
//
// Accepted as files come: a UTF-8 byte-order mark, CRLF line ends, lines
// starting with '#' (comments, a provenance line), blank lines, fields in
// double quotes, ';' or tab as the separator when the header has no ','.
// Rows with a missing or non-finite field (or the wrong field count), or a
// reading outside the given bounds (the fault envelope: a reading there is
// a fault or a glitch of the sensor, not data), are skipped and counted;
// above max_bad_share of the rows the log is refused.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace adp::cli {

struct DataLogInfo {
  std::string path;
  std::string layout = "transitions";         // or "per_tick"
  std::string run_columns;                    // "episode", "t", "episode, t" or "none"
  Eigen::Index rows = 0;                      // data rows in the file
  Eigen::Index skipped = 0;                   // rows with a bad field or a reading outside the bounds
  std::vector<std::string> skipped_examples;  // the first few, "line L: reason"
  std::vector<std::string> ignored_columns;
  Eigen::Index runs = 0;
  Eigen::Index chained = 0;  // transitions followed by one that starts from their x_next reading
  // With a t column: pairs of consecutive rows of one episode, and of those
  // the ones whose t does not rise (a break between runs each).
  Eigen::Index t_pairs = 0, t_not_rising = 0;
};

struct DataLog {
  int n = 0, m = 0;
  Eigen::MatrixXd X, V, U, Xnext;  // columns are transitions, in file order
  // run[k]: the run transition k belongs to (0-based, rising through the
  // file); empty means every transition is its own run.
  std::vector<Eigen::Index> run;
  // chained[k]: transition k + 1 starts from the very reading transition k
  // ended on (same run); empty means none does.
  std::vector<char> chained;
  // line[k]: the file's line (1-based) of the row transition k starts from.
  std::vector<int> line;
  DataLogInfo info;
  Eigen::Index size() const { return X.cols(); }
  // The run of transition k (k itself when run is empty).
  Eigen::Index run_of(Eigen::Index k) const { return run.empty() ? k : run[static_cast<std::size_t>(k)]; }
};

std::string datalog_header(int n, int m);

// Errors name the file and, where there is one, the line: a header without
// the columns of n states and m inputs (naming what it has), a column named
// twice, too many skipped rows (with the first examples), fewer than
// min_rows transitions.
// The readings a log's x and x_next may hold (empty: any finite one), and
// what the range is called in the skipped rows' examples; the same for the
// commands v (a reading far beyond what was sent is a glitch of the log).
struct ReadingBounds {
  Eigen::VectorXd min, max;
  std::string name;  // "the fault envelope"
  Eigen::VectorXd command_min, command_max;
  std::string command_name;
};
DataLog read_datalog(const std::string& path, int n, int m, int min_rows, double max_bad_share = 0.05,
                     const ReadingBounds& bounds = {});

// The log as CSV text: `comment` (a '#' line, see provenance.hpp) first,
// then the header and transition rows in time order, at full precision,
// with an `episode` column (the run of each transition; every transition
// its own when log.run is empty); per_tick writes x, v, u rows instead, one
// run after the other, so the last transition of each run (whose next state
// no row holds) is not kept.
std::string datalog_csv(const DataLog& log, const std::string& comment, bool per_tick = false);

// At most max_rows transitions of log, evenly spaced (row floor(i N / K)),
// all of them when it has no more; each keeps its run, and stays chained
// only to a kept neighbour.
DataLog subsample(const DataLog& log, Eigen::Index max_rows);

// The log's content, as 16 hex digits: a hash of its dimensions and of each
// transition's readings and run, in order (not of the file's bytes: the
// same log with other line ends, comments or column order gives the same;
// a log collected in memory gives what its CSV reads back as). What an identification was made from (provenance.hpp).
std::string log_fingerprint(const DataLog& log);

}  // namespace adp::cli
