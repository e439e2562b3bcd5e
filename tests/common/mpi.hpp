#pragma once
// What the MPI tests share: where mpirun is, whether sphdisc was built with
// MPI, the skip when either is missing, and the ranks a launch started.
#include <gtest/gtest.h>

#include <dirent.h>
#include <sys/types.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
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

// The processes mpirun started, by rank (their environment names it).
inline std::map<int, pid_t> ranks_of(pid_t launcher) {
  std::map<int, pid_t> found;
  DIR* d = opendir("/proc");
  if (!d) return found;
  while (dirent* e = readdir(d)) {
    const pid_t pid = static_cast<pid_t>(std::atoi(e->d_name));
    if (pid <= 0) continue;
    std::ifstream st("/proc/" + std::to_string(pid) + "/stat");
    std::string stat;
    std::getline(st, stat);
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    char state;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid != launcher) continue;
    std::string env = slurp("/proc/" + std::to_string(pid) + "/environ");
    const std::string key = std::string("OMPI_COMM_WORLD_RANK=");
    for (std::size_t at = 0; at < env.size(); at = env.find('\0', at) + 1) {
      if (env.compare(at, key.size(), key) == 0) found[std::atoi(env.c_str() + at + key.size())] = pid;
      if (env.find('\0', at) == std::string::npos) break;
    }
  }
  closedir(d);
  return found;
}

// Whether the process runs (a zombie, dead and not yet reaped, does not).
inline bool alive(pid_t pid) {
  std::ifstream st("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  if (!std::getline(st, stat)) return false;
  const auto close = stat.rfind(')');
  return close != std::string::npos && stat.size() > close + 2 && stat[close + 2] != 'Z';
}

}  // namespace test

#define SKIP_WITHOUT_MPI()                                                        \
  do {                                                                            \
    if (!test::kBuiltWithMpi) GTEST_SKIP() << "built without MPI (SPHDISC_MPI)";  \
    if (test::mpirun_path().empty()) GTEST_SKIP() << "mpirun is not on the PATH"; \
  } while (0)
