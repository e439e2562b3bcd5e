// sphdisc: one executable, subcommands registered by the cmd_*.cpp files.
#include <algorithm>
#include <iostream>
#include <map>
#include <string>

#include "command.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/output_claim.hpp"
#include "sphdisc/processes.hpp"
#include "sphdisc/version.hpp"

namespace sphdisc::app {
std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace sphdisc::app

int main(int argc, char** argv) {
  using namespace sphdisc;
  processes::Session processes_session(argc, argv);
  set_command_line(argc, argv);
  CLI::App cli{"sphdisc: SPH accretion discs in close binaries and their synthetic observations"};
  cli.set_version_flag("--version", std::string(kVersion) + " (" + kGitRevision + ")");
  cli.require_subcommand(1);
  auto& commands = app::registry();
  std::sort(commands.begin(), commands.end(),
            [](const app::Command& a, const app::Command& b) { return a.name < b.name; });
  std::map<CLI::App*, std::function<int()>> actions;
  for (auto& c : commands) {
    CLI::App* sub = cli.add_subcommand(c.name, c.description);
    actions[sub] = c.setup(*sub);
  }
  std::string names;
  bool known = false;
  for (auto& c : commands) {
    names += (names.empty() ? "" : ", ") + c.name;
    known = known || (argc > 1 && c.name == argv[1]);
  }
  if (argc > 1 && argv[1][0] != '-' && !known) {
    std::cerr << "sphdisc: error: unknown subcommand '" << argv[1] << "' (expected one of: " << names
              << ")\n";
    return static_cast<int>(ExitCode::kBadInput);
  }
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; usage errors are bad input (exit code 2),
    // reported like every other error: one line on stderr.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return cli.exit(e);
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n') c = ' ';
    std::cerr << "sphdisc: error: " << what << " (see sphdisc --help)\n";
    return static_cast<int>(ExitCode::kBadInput);
  }
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) return action();
  } catch (const Error& e) {
    std::cerr << "sphdisc: error: " << e.what() << "\n";
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    std::cerr << "sphdisc: internal error: " << e.what() << "\n";
    return static_cast<int>(ExitCode::kRuntime);
  }
  return 0;
}
