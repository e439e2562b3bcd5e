#pragma once
// Runs programs (the real sphdisc binary, SPHDISC_BINARY, and the tools the
// tests check files with) as child processes, for tests that check exit codes,
// stdout, stderr and what a killed run leaves behind.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/scratch.hpp"

namespace test {

struct Child {
  pid_t pid = -1;
  std::string out_file, err_file;
};

// Starts `args` (args[0] is the program) with OMP_NUM_THREADS=threads,
// stdout and stderr into files.
inline Child spawn(const std::vector<std::string>& args, int threads, const std::string& log_stem) {
  Child c;
  c.out_file = log_stem + ".out";
  c.err_file = log_stem + ".err";
  c.pid = fork();
  if (c.pid == 0) {
    setenv("OMP_NUM_THREADS", std::to_string(threads).c_str(), 1);
    const int o = open(c.out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = open(c.err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(o, 1);
    dup2(e, 2);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return c;
}

// Exit status: the exit code, or 128 + signal if killed (as a shell reports it).
inline int decode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

inline int wait_for(const Child& c) {
  int status = 0;
  waitpid(c.pid, &status, 0);
  return decode(status);
}

// True (and *rc set) if the child has already exited.
inline bool exited(const Child& c, int* rc) {
  int status = 0;
  if (waitpid(c.pid, &status, WNOHANG) == c.pid) {
    *rc = decode(status);
    return true;
  }
  return false;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A table's text without its '#' comment lines (they name the run that wrote
// it): for comparing two runs' CSV files byte for byte.
inline std::string slurp_without_comments(const std::string& path) {
  std::istringstream in(slurp(path));
  std::string text, line;
  while (std::getline(in, line))
    if (line.empty() || line[0] != '#') text += line + "\n";
  return text;
}

struct Result {
  int rc = -1;
  std::string out, err;
};

inline Result run(const std::vector<std::string>& args, const std::string& log_stem, int threads = 1) {
  const Child c = spawn(args, threads, log_stem);
  Result r;
  r.rc = wait_for(c);
  r.out = slurp(c.out_file);
  r.err = slurp(c.err_file);
  return r;
}

enum class Streams {
  kSeparate,  // Result::out is stdout, Result::err stderr
  kMerged,    // Result::out holds both, in the order they were written
};

// `cmd` through /bin/sh, its output captured in the scratch folder: the exit
// code as a shell reports it (128 + signal when killed).
inline Result shell(const std::string& cmd, Streams streams = Streams::kSeparate) {
  static int calls = 0;
  const std::string stem = scratch_path("shell_" + std::to_string(calls++)).string();
  const bool merged = streams == Streams::kMerged;
  const std::string full =
      "(" + cmd + ") >'" + stem + ".out' 2>" + (merged ? std::string("&1") : "'" + stem + ".err'");
  Result r;
  r.rc = decode(std::system(full.c_str()));
  r.out = slurp(stem + ".out");
  if (!merged) r.err = slurp(stem + ".err");
  std::remove((stem + ".out").c_str());
  std::remove((stem + ".err").c_str());
  return r;
}

// The sphdisc binary with `args` (a shell word list), as shell() runs it.
inline Result run_sphdisc(const std::string& args, Streams streams = Streams::kSeparate) {
  return shell(std::string(SPHDISC_BINARY) + " " + args, streams);
}

}  // namespace test
