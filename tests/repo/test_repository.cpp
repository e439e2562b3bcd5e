// The repository stands alone: a user's clone has nothing beside it, so no tracked file may
// point outside it (the team's reference folder next to the checkout) or cite the team's issue
// tracker, which a reader of the code does not have. The patterns are assembled at run time so
// that this file does not match itself.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {
const fs::path kRoot = SPHDISC_SOURCE_DIR;

// Tracked files from git when the tree is a clone; otherwise every file outside build and
// output folders (an unpacked tarball has no .git).
std::vector<fs::path> tracked_files() {
  std::vector<fs::path> files;
  if (fs::exists(kRoot / ".git")) {
    const std::string cmd = "git -C '" + kRoot.string() + "' ls-files -z 2>/dev/null";
    if (FILE* p = popen(cmd.c_str(), "r")) {
      std::string name;
      for (int c; (c = std::fgetc(p)) != EOF;) {
        if (c == '\0') {
          files.push_back(kRoot / name);
          name.clear();
        } else {
          name.push_back(static_cast<char>(c));
        }
      }
      if (pclose(p) == 0 && !files.empty()) return files;
      files.clear();
    }
  }
  for (auto it = fs::recursive_directory_iterator(kRoot); it != fs::recursive_directory_iterator(); ++it) {
    const std::string top = fs::relative(it->path(), kRoot).begin()->string();
    if (it->is_directory() && (top.rfind("build", 0) == 0 || top.rfind("out", 0) == 0 || top == ".git")) {
      it.disable_recursion_pending();
    } else if (it->is_regular_file()) {
      files.push_back(it->path());
    }
  }
  return files;
}

// Lines of every text file (files with a NUL byte in their first 8 kB are binary) that match.
std::vector<std::string> matches(const std::regex& pattern) {
  std::vector<std::string> hits;
  for (const fs::path& f : tracked_files()) {
    std::ifstream in(f, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    if (text.substr(0, 8192).find('\0') != std::string::npos) continue;
    std::istringstream lines(text);
    std::string line;
    for (int n = 1; std::getline(lines, line); ++n) {
      if (std::regex_search(line, pattern)) {
        hits.push_back(fs::relative(f, kRoot).string() + ":" + std::to_string(n) + ": " + line.substr(0, 120));
      }
    }
  }
  return hits;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += "\n  " + x;
  return s;
}
}  // namespace

TEST(Repository, ListsItsOwnFiles) {
  // The scans below are only meaningful if they see the tree: the README, this test and the
  // observed data set must be among the files.
  const auto files = tracked_files();
  auto has = [&](const char* rel) {
    return std::find(files.begin(), files.end(), kRoot / rel) != files.end();
  };
  EXPECT_TRUE(has("README.md"));
  EXPECT_TRUE(has("tests/repo/test_repository.cpp"));
  EXPECT_TRUE(has("data/observed/ugem99/ugem0all.fas"));
}

TEST(Repository, NoFileNeedsAFolderOutsideTheRepository) {
  const std::string sibling = std::string("\\.\\./") + "shared";
  const auto hits = matches(std::regex(sibling + "|SHARED" + "_DIR"));
  EXPECT_TRUE(hits.empty()) << "tracked files refer to a folder beside the repository:" << joined(hits);
}

TEST(Repository, NoCommentOrDocCitesTheTeamTracker) {
  const std::string issue = std::string("\\b[Ii]ssues? ") + "#?[0-9]+";
  const std::string notes = std::string("\\b(design|peers|style)") + "\\.md\\b";
  const auto hits = matches(std::regex(issue + "|" + notes));
  EXPECT_TRUE(hits.empty()) << "tracked files cite the team's issues or notes:" << joined(hits);
}
