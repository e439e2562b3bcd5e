#pragma once
// Subcommand registry: each apps/cmd_*.cpp registers one subcommand at static
// initialisation, so adding a command never touches main.cpp.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace sphdisc::app {

// Which processes run a subcommand's action under mpirun (docs/robustness.md
// "Under mpirun"). Without MPI or mpirun there is one process and both are the same.
enum class Processes {
  // Rank 0 runs it; the other processes wait, without spinning, and end with
  // its exit code. For the commands whose work does not spread.
  kRootOnly,
  // Every process runs it, and the action spreads the work itself (one
  // decomposed simulation; an ensemble of runs, sphdisc/ensemble.hpp). It
  // writes output and progress from rank 0 only.
  kAll,
};

struct Command {
  std::string name;
  std::string description;
  // Adds the subcommand's options to `sub` and returns the action to run when it
  // is chosen. The action returns the process exit code.
  std::function<std::function<int()>(CLI::App& sub)> setup;
  Processes processes = Processes::kRootOnly;
};

std::vector<Command>& registry();

struct Register {
  explicit Register(Command c) { registry().push_back(std::move(c)); }
};

}  // namespace sphdisc::app
