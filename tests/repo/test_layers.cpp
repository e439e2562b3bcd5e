// The libraries stack in one direction: sph (simulation, geometry, file
// helpers) at the bottom, observe (snapshot files -> observables) above it
// using only sph's geometry, conventions and file helpers, and the studies
// (apps/studies: run scenes, measure observables) above both. Checked on the
// include lines, so that a new dependency is a deliberate edit of the lists here.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {
const fs::path kRoot = SPHDISC_SOURCE_DIR;

// The "sphdisc/..." headers included by the C++ files below `dir`, as
// "file: header" lines.
std::vector<std::pair<std::string, std::string>> includes(const fs::path& dir) {
  static const std::regex inc(R"(^\s*#\s*include\s*"(sphdisc/[^"]+)\")");
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& e : fs::recursive_directory_iterator(kRoot / dir)) {
    const std::string ext = e.path().extension().string();
    if (!e.is_regular_file() || (ext != ".cpp" && ext != ".hpp" && ext != ".in")) continue;
    std::ifstream in(e.path());
    std::smatch m;
    for (std::string line; std::getline(in, line);)
      if (std::regex_search(line, m, inc)) out.emplace_back(fs::relative(e.path(), kRoot).string(), m[1].str());
  }
  return out;
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }
}  // namespace

TEST(Layers, ObserveUsesOnlySphGeometryConventionsAndFileHelpers) {
  // What observe may take from sph. Not scene.hpp, simulation.hpp, output.hpp,
  // hydro or the integrators: observe reads snapshot files, it runs nothing.
  const std::set<std::string> allowed = {
      "sphdisc/error.hpp",     "sphdisc/files.hpp",           "sphdisc/output_claim.hpp",
      "sphdisc/roche.hpp",     "sphdisc/units.hpp",           "sphdisc/kernel.hpp",
      "sphdisc/particles.hpp", "sphdisc/snapshot_layout.hpp", "sphdisc/version.hpp"};
  const auto inc = includes("observe");
  ASSERT_FALSE(inc.empty());
  for (const auto& [file, header] : inc) {
    if (starts_with(header, "sphdisc/observe/") || starts_with(header, "sphdisc/internal/")) continue;
    EXPECT_TRUE(allowed.count(header)) << file << " includes " << header
                                       << ": observe uses only sph's geometry, conventions and file helpers";
  }
}

TEST(Layers, NoLibraryIncludesTheOnesAboveIt) {
  for (const auto& [file, header] : includes("sph")) {
    EXPECT_FALSE(starts_with(header, "sphdisc/observe/")) << file << " includes " << header;
    EXPECT_FALSE(starts_with(header, "sphdisc/studies/")) << file << " includes " << header;
  }
  for (const auto& [file, header] : includes("observe"))
    EXPECT_FALSE(starts_with(header, "sphdisc/studies/")) << file << " includes " << header;
  // The studies are where scenes are run and measured.
  const auto studies = includes("apps/studies");
  const auto has = [&](const std::string& h) {
    return std::any_of(studies.begin(), studies.end(), [&](const auto& p) { return p.second == h; });
  };
  EXPECT_TRUE(has("sphdisc/scene.hpp"));
  EXPECT_TRUE(has("sphdisc/observe/line_profiles.hpp"));
}
