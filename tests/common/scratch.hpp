#pragma once
// Scratch folders for the tests: one per test process, in the system's temp
// folder, named after the test program and the process id, so that tests run
// in parallel (ctest runs each test in its own process) never share one. It is
// made on first use and removed when the program ends if every test passed;
// after a failure it is kept for a look.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>  // program_invocation_short_name (glibc)
#include <filesystem>
#include <string>
#include <system_error>

namespace test {

namespace detail {
inline bool& scratch_made() {
  static bool made = false;
  return made;
}
}  // namespace detail

// This process's scratch folder, /tmp/sphdisc_<program>_<pid>, made fresh on first use.
inline const std::filesystem::path& scratch_root() {
  static const std::filesystem::path root = [] {
    const auto p = std::filesystem::temp_directory_path() /
                   (std::string("sphdisc_") + program_invocation_short_name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    detail::scratch_made() = true;
    return p;
  }();
  return root;
}

// `name` inside the scratch folder (which exists); nothing is made or removed there.
inline std::filesystem::path scratch_path(const std::string& name) { return scratch_root() / name; }

// A fresh, empty folder `name` inside the scratch folder.
inline std::filesystem::path scratch(const std::string& name) {
  const auto p = scratch_root() / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

namespace detail {
struct RemoveScratch : ::testing::Environment {
  void TearDown() override {
    if (!scratch_made() || ::testing::UnitTest::GetInstance()->Failed()) return;
    std::error_code ec;
    std::filesystem::remove_all(scratch_root(), ec);
  }
};
inline ::testing::Environment* const kRemoveScratch = ::testing::AddGlobalTestEnvironment(new RemoveScratch);
}  // namespace detail

}  // namespace test
