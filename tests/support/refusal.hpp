// The refusal contract of every adp verb, checked in one place: a non-zero
// exit (not a signal), one line on stderr starting "adp: error:", and
// nothing under the sandbox changed (each change named).
#pragma once

#include <catch2/catch.hpp>

#include <string>
#include <utility>
#include <vector>

#include "adp_process.hpp"

namespace test_support {

// Runs adp in s with args (and env_set); returns its stderr.
inline std::string refused(const Sandbox& s, const std::vector<std::string>& args,
                           const std::vector<std::pair<std::string, std::string>>& env_set = {}) {
  const auto before = snapshot(s.dir());
  const Result r = run_adp(s, args, env_set);
  INFO("adp " << (args.empty() ? std::string() : args.front()) << "\nstderr: " << r.err);
  CHECK(r.code != 0);
  CHECK(r.signal == 0);
  CHECK(line_count(r.err) == 1);
  CHECK_THAT(r.err, Catch::Matchers::StartsWith("adp: error:"));
  for (const std::string& d : differences(before, snapshot(s.dir()))) FAIL_CHECK("changed: " << d);
  return r.err;
}

}  // namespace test_support
