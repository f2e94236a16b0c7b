#pragma once
// Runs `dancerl ARGS` (the binary under test: $DANCERL_EXE, else the one CMake built) the way
// a user would, with stdout and stderr together, and returns its exit code and output.
// run_dancerl_split keeps the two streams apart, for tests that check what goes where.

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>

#include "tests/support/text_file.hpp"

namespace dancerl::testing {

struct CommandResult {
  int exit_code = -1;  // -1: it did not exit normally (killed by a signal: a crash)
  std::string output;
};

inline std::string dancerl_exe() {
  const char* exe = std::getenv("DANCERL_EXE");
  return exe != nullptr ? exe : DANCERL_EXE;
}

// A shell command line: what it printed (as the line redirects it) and its exit code.
inline CommandResult run_shell(const std::string& command) {
  CommandResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// with_stderr = false drops stderr (progress lines) and keeps stdout alone.
inline CommandResult run_dancerl(const std::string& args, bool with_stderr = true) {
  return run_shell(dancerl_exe() + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null"));
}

struct SplitResult {
  int exit_code = -1;  // as in CommandResult
  std::string out, err;
};

// `dancerl ARGS` with stdout and stderr apart: a command's result on stdout and its one-line
// errors on stderr are both part of its contract. stderr goes through `dir`/stderr.txt (a
// file, so a chatty stderr cannot block on a pipe nobody reads while stdout is being read);
// `dir` must exist and a later run overwrites the file.
inline SplitResult run_dancerl_split(const std::string& args, const std::filesystem::path& dir) {
  const std::filesystem::path err = dir / "stderr.txt";
  CommandResult r = run_shell("'" + dancerl_exe() + "' " + args + " 2>'" + err.string() + "'");
  return {r.exit_code, std::move(r.output), read_text(err)};
}

}  // namespace dancerl::testing
