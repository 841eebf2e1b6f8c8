// Tests that cannot run are reported as "not run", never as passed: a missing input fails the test
// unless STRATA_ALLOW_MISSING_INPUTS=1 opts out, and then the program exits with kNotRunStatus
// (ctest's SKIP_RETURN_CODE, tests/CMakeLists.txt) when nothing else failed (mpi_main.cpp).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace strata::test {

// The exit status ctest reports as "not run" (SKIP_RETURN_CODE of the unit and regression tests).
constexpr int kNotRunStatus = 77;

// How many checks of this program were not run (their reasons are printed as "[ NOT RUN ]").
inline int& not_run_count() {
  static int count = 0;
  return count;
}

inline void note_not_run(const std::string& why) {
  ++not_run_count();
  std::printf("[ NOT RUN  ] %s\n", why.c_str());
  std::fflush(stdout);
}

// Whether the user opted out of the inputs that live outside the checkout (STRATA_ALLOW_MISSING_INPUTS=1).
inline bool missing_inputs_allowed() {
  const char* v = std::getenv("STRATA_ALLOW_MISSING_INPUTS");
  return v != nullptr && std::string(v) == "1";
}

// True when `path` exists. Otherwise a failure, or (opted out) a "not run" note; the caller skips.
inline bool require_input(const std::string& path) {
  if (std::filesystem::exists(path)) return true;
  if (missing_inputs_allowed()) {
    note_not_run("input absent (STRATA_ALLOW_MISSING_INPUTS=1): " + path);
  } else {
    ADD_FAILURE() << "input absent: " << path << " (set STRATA_ALLOW_MISSING_INPUTS=1 to report the test as not run)";
  }
  return false;
}

}  // namespace strata::test

// In a TEST body: the test stops here when `path` is absent (failed, or not run when opted out).
#define STRATA_REQUIRE_INPUT(path)                                        \
  do {                                                                    \
    if (!::strata::test::require_input(path)) GTEST_SKIP() << "absent: " << (path); \
  } while (0)
