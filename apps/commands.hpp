// commands.hpp — the subcommands of the a1slam tool. Each adds its subcommand and options to
// the parent app and returns the action to run when that subcommand is chosen.
#pragma once

#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <functional>

namespace a1slam::app {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// A check for numeric options: finite and at least `min` (above it when `strict`), with a
/// message naming the bound rather than CLI11's range up to DBL_MAX.
inline CLI::Validator number_at_least(double min, bool strict = false) {
  return CLI::Validator(
      [min, strict](std::string& text) -> std::string {
        double value = 0.0;
        const bool parsed = CLI::detail::lexical_cast(text, value);
        if (parsed && std::isfinite(value) && (strict ? value > min : value >= min)) return "";
        return fmt::format("must be a number {} {:g}, got '{}'", strict ? ">" : ">=", min, text);
      },
      strict ? "NUMBER > " + fmt::format("{:g}", min) : "NUMBER >= " + fmt::format("{:g}", min));
}

Command add_info_command(CLI::App& parent);
Command add_simulate_command(CLI::App& parent);
Command add_eval_command(CLI::App& parent);
Command add_run_command(CLI::App& parent);
Command add_map_command(CLI::App& parent);
Command add_report_command(CLI::App& parent);

}  // namespace a1slam::app
