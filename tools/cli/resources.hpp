// What the verbs may read, hold and spend before they refuse or warn, and
// the progress line of the long stages.
//
// Input files have size limits per kind (input_limits); --max-input-mb
// raises them all. Before the work starts, a verb's memory estimate is held
// against the memory the machine has free (MemAvailable, or
// $ADP_MEMORY_AVAILABLE_MB where set, to keep adp below a share of a shared
// machine) and refused with the estimate; a time estimate of more than an
// hour is a warning with the estimate.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace adp::cli {

struct Config;

struct InputLimits {
  std::uint64_t config = 1000000;      // a TOML config or fault schedule
  std::uint64_t log = 2000000000;      // a data log (CSV): about 15 million transitions of a 2-state plant
  std::uint64_t artifact = 256000000;  // a JSON artifact or report
  std::uint64_t blob = 16000000;       // a parameter blob
};
const InputLimits& input_limits();
// --max-input-mb: every limit at least `megabytes` MB.
void raise_input_limits(std::uint64_t megabytes);
std::string input_limit_hint();  // "--max-input-mb raises it"

// What one stage would take, before it starts.
struct Estimate {
  std::string stage;  // "identify", ...
  std::string what;   // the settings that make it large, for the message
  double bytes = 0;   // peak memory
  double seconds = 0;
};

Estimate estimate_collect(const Config& c, long long samples);
Estimate estimate_read_log(std::uint64_t file_bytes);
Estimate estimate_identify(const Config& c, long long transitions);
Estimate estimate_train(const Config& c);
// A run of `steps` recorded ticks after a warm-up of `warmup` ticks, whose
// telemetry is held only if `keep_warmup` (adp robustness's studies).
Estimate estimate_sil(const Config& c, long long steps, long long warmup = 0, bool keep_warmup = false);
Estimate estimate_verify(const Config& c, long long points);
Estimate estimate_faults(const Config& c, long long runs, long long steps);
// Every stage of adp run.
// Rows a CSV data log of `bytes` holds, roughly (about 20 bytes a field),
// for the estimates before reading it.
long long rows_of_log(std::uint64_t bytes, const Config& c);
// log_bytes: the size of the data log adp run --log reads (-1: it collects).
std::vector<Estimate> estimate_run(const Config& c, long long log_bytes = -1);

// The memory adp may use: $ADP_MEMORY_AVAILABLE_MB, else MemAvailable of
// /proc/meminfo; 0 if unknown (then nothing is refused).
double available_memory_bytes();
// Refuses (std::runtime_error) the largest estimate above the available
// memory, naming it; prints one warning line on stderr when the estimates
// add up to more than an hour.
void check_resources(const std::vector<Estimate>& estimates);

// A line that updates in place on a terminal (stderr is a tty), and nothing
// otherwise, so logs and tests stay clean: "identify: model fit, step 12/200".
class Progress {
 public:
  explicit Progress(std::string stage);
  ~Progress();  // ends the line
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void update(const std::string& text);          // at most ~10 redraws a second
  void update(long long done, long long total);  // "done/total"
  static bool enabled();                         // stderr is a terminal
  // Clears a pending progress line (before an error or an interrupt line).
  static void clear_line() noexcept;

 private:
  std::string stage_;
  double last_ = -1.0;
};

}  // namespace adp::cli
