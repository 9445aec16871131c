#pragma once
// Test helper: runs a command line through the shell and keeps its exit code and its output
// (stdout and stderr together), for tests of the `cellpath` command line.

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace cellpath::testing {

struct CliResult {
  int exit_code = -1;
  std::string output;
};

inline CliResult RunCommand(const std::string& command_line) {
  const std::string command = command_line + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  CliResult r;
  if (pipe == nullptr) return r;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace cellpath::testing
