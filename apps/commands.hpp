// commands.hpp — the subcommands of the a1slam tool. Each adds its subcommand and options to
// the parent app and returns the action to run when that subcommand is chosen.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace a1slam::app {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command add_info_command(CLI::App& parent);
Command add_simulate_command(CLI::App& parent);
Command add_eval_command(CLI::App& parent);
Command add_run_command(CLI::App& parent);
Command add_map_command(CLI::App& parent);

}  // namespace a1slam::app
