// commands.hpp — the subcommands of the a1slam tool. Each adds its subcommand and options to
// the parent app and returns the action to run when that subcommand is chosen.
#pragma once

#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

#include "a1slam/se2.hpp"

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

/// --initial-pose's "x,y,theta_deg" (m, m, deg); std::invalid_argument when it is not that.
inline std::array<double, 3> parse_initial_pose(const std::string& text) {
  std::array<double, 3> pose{};
  char end = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &pose[0], &pose[1], &pose[2], &end) != 3)
    throw std::invalid_argument("--initial-pose expects x,y,theta_deg, got '" + text + "'");
  return pose;
}

/// --initial-pose as a pose in a saved map (for localize and a continued session); absurd
/// values (beyond 1e7 m or 360 degrees, not finite) are std::invalid_argument.
inline SE2 pose_in_map(const std::string& text) {
  const auto [x, y, theta_deg] = parse_initial_pose(text);
  if (!(std::abs(x) <= 1e7 && std::abs(y) <= 1e7 && std::abs(theta_deg) <= 360.0))
    throw std::invalid_argument("--initial-pose '" + text +
                                "': x and y must be within 1e7 m, theta_deg within 360");
  return SE2(x, y, theta_deg * kRadPerDeg);
}

/// Refuses an output directory that holds `input` (a saved map or session): the run's outputs
/// there would replace it before the run is done.
inline void refuse_output_holding(const std::string& input, const std::string& output) {
  std::error_code error;
  if (std::filesystem::equivalent(std::filesystem::absolute(input).parent_path(), output, error)) {
    throw std::invalid_argument(output + ": holds " + input +
                                ", which the outputs written there would replace: write them to "
                                "another directory");
  }
}

Command add_info_command(CLI::App& parent);
Command add_simulate_command(CLI::App& parent);
Command add_eval_command(CLI::App& parent);
Command add_run_command(CLI::App& parent);
Command add_map_command(CLI::App& parent);
Command add_report_command(CLI::App& parent);
Command add_localize_command(CLI::App& parent);

}  // namespace a1slam::app
