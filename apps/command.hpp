#pragma once
// Subcommand registry: each apps/cmd_*.cpp registers one subcommand at static
// initialisation, so adding a command never touches main.cpp.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace sphdisc::app {

struct Command {
  std::string name;
  std::string description;
  // Adds the subcommand's options to `sub` and returns the action to run when it
  // is chosen. The action returns the process exit code.
  std::function<std::function<int()>(CLI::App& sub)> setup;
};

std::vector<Command>& registry();

struct Register {
  explicit Register(Command c) { registry().push_back(std::move(c)); }
};

}  // namespace sphdisc::app
