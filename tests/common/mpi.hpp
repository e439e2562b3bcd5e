#pragma once
// What the MPI tests share: where mpirun is, whether sphdisc was built with
// MPI, and the skip when either is missing.
#include <gtest/gtest.h>

#include <string>

#include "process.hpp"

namespace test {

#ifdef SPHDISC_HAVE_MPI
inline constexpr bool kBuiltWithMpi = true;
#else
inline constexpr bool kBuiltWithMpi = false;
#endif

// mpirun's path, or empty when it is not on the PATH (looked up once).
inline const std::string& mpirun_path() {
  static const std::string path = [] {
    const auto r = shell("command -v mpirun");
    std::string p = r.out;
    while (!p.empty() && (p.back() == '\n' || p.back() == ' ')) p.pop_back();
    return r.rc == 0 ? p : std::string();
  }();
  return path;
}

}  // namespace test

#define SKIP_WITHOUT_MPI()                                                        \
  do {                                                                            \
    if (!test::kBuiltWithMpi) GTEST_SKIP() << "built without MPI (SPHDISC_MPI)";  \
    if (test::mpirun_path().empty()) GTEST_SKIP() << "mpirun is not on the PATH"; \
  } while (0)
