#pragma once
// cellpathd as a child process of a test: started on an ephemeral loopback port (read from
// the line it prints), killed when the object goes out of scope; or run until it exits, for
// the flags it refuses (RunCellpathd).

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace cellpath::testing {

class CellpathdProcess {
 public:
  using Clock = std::chrono::steady_clock;

  /// Starts `binary --listen 127.0.0.1:0 --cells cells_root extra...` (a --listen in `extra`
  /// wins: the last one counts); its stderr (the request log) goes to `stderr_path` when given.
  CellpathdProcess(const std::string& binary, const std::string& cells_root,
                   const std::vector<std::string>& extra = {},
                   const std::string& stderr_path = "") {
    int out[2];
    EXPECT_EQ(pipe(out), 0);
    pid_ = fork();
    if (pid_ == 0) {
      if (!stderr_path.empty()) {
        if (std::FILE* log = std::fopen(stderr_path.c_str(), "w"); log != nullptr) {
          dup2(fileno(log), STDERR_FILENO);
        }
      }
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      std::vector<std::string> args = {binary, "--listen", "127.0.0.1:0", "--cells", cells_root};
      args.insert(args.end(), extra.begin(), extra.end());
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(binary.c_str(), argv.data());
      _exit(127);
    }
    close(out[1]);
    stdout_ = fdopen(out[0], "r");
    char line[512];
    // "cellpathd: listening on HOST:PORT, cells root ..."
    if (stdout_ != nullptr && std::fgets(line, sizeof line, stdout_) != nullptr) {
      const std::string text = line;
      const size_t at = text.find("listening on ");
      const size_t comma = text.find(',', at);
      const size_t colon = at == std::string::npos || comma == std::string::npos
                               ? std::string::npos
                               : text.rfind(':', comma);
      if (colon != std::string::npos && colon > at) port_ = std::atoi(text.c_str() + colon + 1);
    }
    EXPECT_GT(port_, 0) << "cellpathd did not report its port";
  }
  ~CellpathdProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (stdout_ != nullptr) std::fclose(stdout_);
  }
  CellpathdProcess(const CellpathdProcess&) = delete;
  CellpathdProcess& operator=(const CellpathdProcess&) = delete;

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  void Signal(int signal) { kill(pid_, signal); }
  /// The exit status (128 + signal when killed), or −1 when it did not exit within timeout.
  int Wait(std::chrono::milliseconds timeout) {
    const Clock::time_point until = Clock::now() + timeout;
    while (Clock::now() < until) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  FILE* stdout_ = nullptr;
  int port_ = 0;
  bool exited_ = false;
};

/// What a cellpathd run to its end printed and how it ended.
struct CellpathdExit {
  int exit_code = -1;  ///< its exit status, 128 + signal when killed, −1 when still running
  std::string output;  ///< stdout and stderr
};

/// Runs `binary args...` and waits up to `timeout` for it to exit (killing it after that),
/// for flags that must make it refuse to start.
inline CellpathdExit RunCellpathd(const std::string& binary, const std::vector<std::string>& args,
                                  std::chrono::milliseconds timeout) {
  CellpathdExit result;
  int out[2];
  if (pipe(out) != 0) return result;
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    dup2(out[1], STDERR_FILENO);
    close(out[0]);
    close(out[1]);
    std::vector<std::string> all = {binary};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  close(out[1]);
  const auto until = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  bool exited = false;
  while (std::chrono::steady_clock::now() < until) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!exited) {
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
  } else {
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  char buffer[4096];
  for (ssize_t n; (n = read(out[0], buffer, sizeof buffer)) > 0;) result.output.append(buffer, n);
  close(out[0]);
  return result;
}

}  // namespace cellpath::testing
