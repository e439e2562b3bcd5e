// sphdisc: one executable, subcommands registered by the cmd_*.cpp files.
#include <algorithm>
#include <iostream>
#include <map>
#include <string>

#include "command.hpp"
#include "sphdisc/ensemble.hpp"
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

namespace {
using namespace sphdisc;

// The action's exit code; an error is reported as one line on stderr. Under
// mpirun (docs/robustness.md "Under mpirun"): an error every process agreed on
// (ensemble::agree) is reported by one of them and each returns its code; any
// other error in an action that runs on every process ends the whole job at
// once (MPI_Abort), since the others may be waiting for this one.
int run_action(const std::function<int()>& action, app::Processes which) {
  const bool spread = processes::job_size() > 1 && which == app::Processes::kAll;
  auto fail = [&](const std::string& line, int code) {
    std::string where;
    if (processes::job_rank() != 0)
      where = " (process " + std::to_string(processes::job_rank()) + " of " + std::to_string(processes::job_size()) + ")";
    std::cerr << line << where << "\n";
    if (spread) processes::abort_all(code);
    return code;
  };
  try {
    return action();
  } catch (const ensemble::Agreed& e) {
    if (e.report()) std::cerr << e.line() << "\n";
    return e.code();
  } catch (const Error& e) {
    return fail(std::string("sphdisc: error: ") + e.what(), static_cast<int>(e.code()));
  } catch (const std::exception& e) {
    return fail(std::string("sphdisc: internal error: ") + e.what(), static_cast<int>(ExitCode::kRuntime));
  }
}
}  // namespace

int main(int argc, char** argv) {
  using namespace sphdisc;
  processes::Session processes_session(argc, argv);
  // Under mpirun every process parses the same command line and reaches the
  // same verdict on it; rank 0 alone says so (usage errors, --help, --version).
  const bool root = processes::job_rank() == 0;
  set_command_line(argc, argv);
  CLI::App cli{"sphdisc: SPH accretion discs in close binaries and their synthetic observations"};
  cli.set_version_flag("--version", std::string(kVersion) + " (" + kGitRevision + ")");
  cli.require_subcommand(1);
  auto& commands = app::registry();
  std::sort(commands.begin(), commands.end(),
            [](const app::Command& a, const app::Command& b) { return a.name < b.name; });
  struct Chosen {
    std::function<int()> action;
    app::Processes processes;
  };
  std::map<CLI::App*, Chosen> actions;
  for (auto& c : commands) {
    CLI::App* sub = cli.add_subcommand(c.name, c.description);
    actions[sub] = {c.setup(*sub), c.processes};
  }
  std::string names;
  bool known = false;
  for (auto& c : commands) {
    names += (names.empty() ? "" : ", ") + c.name;
    known = known || (argc > 1 && c.name == argv[1]);
  }
  if (argc > 1 && argv[1][0] != '-' && !known) {
    if (root)
      std::cerr << "sphdisc: error: unknown subcommand '" << argv[1] << "' (expected one of: " << names
                << ")\n";
    return static_cast<int>(ExitCode::kBadInput);
  }
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; usage errors are bad input (exit code 2),
    // reported like every other error: one line on stderr.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return root ? cli.exit(e) : 0;
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n') c = ' ';
    if (root) std::cerr << "sphdisc: error: " << what << " (see sphdisc --help)\n";
    return static_cast<int>(ExitCode::kBadInput);
  }
  for (auto& [sub, chosen] : actions) {
    if (!sub->parsed()) continue;
    if (chosen.processes == app::Processes::kAll)
      return ensemble::share_exit_code(run_action(chosen.action, chosen.processes));
    // Root-only: rank 0 runs it alone (whatever it calls sees one process);
    // the others wait for its exit code (a process that dies ends the job:
    // mpirun kills the rest).
    int code = 0;
    if (root) {
      const processes::RunAlone alone;
      code = run_action(chosen.action, chosen.processes);
    }
    return ensemble::share_exit_code(code);
  }
  return 0;
}
