#pragma once
// What the launch commands need of a POSIX shell: quoting a word for it, and running a
// program (found on PATH) to read what it prints.

#include <string>
#include <vector>

namespace dancerl::cli {

// Single-quoted for a POSIX shell, unless it needs no quoting.
inline std::string shell_quote(const std::string& s) {
  if (!s.empty() &&
      s.find_first_not_of(
          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789@%+=:,./_-") ==
          std::string::npos)
    return s;
  std::string out = "'";
  for (char ch : s) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

struct ProgramOutput {
  int exit_code = -1;  // -1: it could not run, or a signal ended it
  std::string out;     // stdout and stderr together
};

// Runs argv[0] (found on PATH) with the others as its arguments and waits for it.
ProgramOutput run_program(const std::vector<std::string>& argv);  // cli/launch_slurm_commands.cpp

}  // namespace dancerl::cli
