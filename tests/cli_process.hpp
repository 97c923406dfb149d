// cli_process.hpp — the a1slam tool run as a user runs it, for the tests: to completion with
// its output, or in the background to be signalled or killed.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

namespace a1slam::test {

struct CliResult {
  int code = 0;
  std::string output;  // stdout and stderr
};

/// Runs `a1slam ARGS` through the shell; the exit code (-1 when it did not exit).
inline CliResult cli(const std::string& args) {
  const std::string command = std::string(A1SLAM_CLI) + " " + args + " 2>&1";
  CliResult r;
  FILE* pipe = popen(command.c_str(), "r");
  std::array<char, 4096> buffer{};
  while (pipe != nullptr && std::fgets(buffer.data(), buffer.size(), pipe) != nullptr)
    r.output += buffer.data();
  const int status = pipe != nullptr ? pclose(pipe) : -1;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// `a1slam ARGS` started in the background, its output in `log`.
class BackgroundCli {
 public:
  BackgroundCli(const std::string& args, const std::filesystem::path& log) {
    const std::string command =
        "exec " + std::string(A1SLAM_CLI) + " " + args + " >" + log.string() + " 2>&1";
    pid_ = fork();
    if (pid_ == 0) {
      execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~BackgroundCli() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  void signal(int s) const { kill(pid_, s); }
  /// Waits up to `seconds` for `path` to exist; whether it does.
  static bool wait_for_file(const std::filesystem::path& path, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (!std::filesystem::exists(path)) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }
  /// The exit code, or 128 + the signal that killed it (as a shell reports it).
  int wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    reaped_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
};

}  // namespace a1slam::test
