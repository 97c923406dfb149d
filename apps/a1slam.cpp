// a1slam — command line tool: run SLAM on logs, simulate data, evaluate trajectories.
#include <fmt/core.h>

#include <exception>
#include <vector>

#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace a1slam::app;
  CLI::App app{"a1slam: fast 2D LiDAR SLAM with sliding-window GICP skip factors"};
  app.set_version_flag("--version", std::string("a1slam ") + A1SLAM_VERSION);
  app.require_subcommand(1);
  const std::vector<Command> commands{add_run_command(app),    add_simulate_command(app),
                                      add_eval_command(app),   add_map_command(app),
                                      add_report_command(app), add_localize_command(app),
                                      add_info_command(app)};
  CLI11_PARSE(app, argc, argv);
  try {
    for (const auto& command : commands) {
      if (command.app->parsed()) return command.run();
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "a1slam: error: {}\n", e.what());
    return 1;
  }
  return 1;
}
