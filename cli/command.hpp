#pragma once
// How a command file of cli/ adds its subcommand to the one `dancerl` executable: it builds
// a CLI11 subcommand and gives it a body with on_run(). The dispatcher (cli/main.cpp) only
// parses and routes; a role's work lives in its own folder behind a plain function and an
// options struct (actor::run_actor, learner::run_learner, ...).

#include <CLI/CLI.hpp>
#include <functional>
#include <sstream>
#include <string>
#include <string_view>

#include "core/common/error.hpp"

namespace dancerl::cli {

// The most worker threads a --threads option takes (a 256-core host; more would only fail
// to start threads).
inline constexpr int kMaxThreads = 256;

// The body of a command: returns the process exit code.
using Body = std::function<int()>;

// Runs `body` when `command` is selected; its return value becomes the exit code. An
// exception escaping `body` (the system refusing a thread, memory, a library's throw) is
// reported as "dancerl: error: COMMAND: unexpected failure: ..." with exit code 1, never an
// abort: bodies need no try/catch of their own.
void on_run(CLI::App* command, Body body);

// The exit code of the command that ran (0 when none set one).
int exit_code();

// Prints "dancerl: error: <message>" on stderr and returns 1, for `return report(e);`.
int report(const Error& error);

// A file a command reads: there, readable, a regular file (a directory, FIFO or device is
// refused before it is opened: reading a FIFO would wait forever) and not empty. The error is
// "PATH: what is wrong".
Status check_readable_file(const std::string& path);
// A folder a command reads: there and a directory.
Status check_readable_dir(const std::string& path);
// A number option at least `min` (or, for greater_than, above it): "must be >= 0, got '-1'",
// where CLI11's NonNegativeNumber and PositiveNumber name the largest double as their upper
// end. The value is a number already (check_values runs first).
CLI::Validator at_least(double min);
CLI::Validator greater_than(double min);
// A number option in [min, max]: "must be in [1e-08, 0.1], got '1e-09'" (CLI11's Range prints
// its bounds with six decimals, 1e-08 as 0.000000); --help shows "TYPE in [min - max]" as
// CLI11's does.
CLI::Validator bounded(double min, double max, std::string description);
template <class T>
CLI::Validator range(T min, T max) {
  std::ostringstream description;
  description << CLI::detail::type_name<T>() << " in [" << min << " - " << max << "]";
  return bounded(static_cast<double>(min), static_cast<double>(max), description.str());
}

// The two as CLI11 checks of an option or positional (`->check(readable_file())`).
CLI::Validator readable_file();
CLI::Validator readable_dir();

// What is wrong with `text` as the value of a number option whose CLI11 type is `kind`
// ("FLOAT", "INT" or "UINT"; any other kind: nothing), or "" when nothing is. CLI11 converts
// with strtold and base-0 strtoll, so by itself it takes "nan" and "inf" (and a range check
// compares false with NaN), reads "010" as 8 and "0x10" as 16, clamps an overflow and wraps
// "-1" around in an unsigned option. These are refused: a FLOAT must be a finite number, an
// INT or UINT a whole number in plain decimal within its 64 bits (a UINT without a sign).
std::string number_problem(std::string_view kind, std::string_view text);
// Puts number_problem in front of the checks of every FLOAT, INT and UINT option of `app` and
// of its subcommands, all the way down, and refuses an empty --out ("" would write into the
// working folder, or fail only after the work); parse_and_run does this before it parses.
void check_values(CLI::App& app);

// Parses the command line and runs the command; a parse error is one line "dancerl: error:
// ..." with exit code 1, as every other error (help and --version print and exit 0).
int parse_and_run(CLI::App& app, int argc, char** argv);

}  // namespace dancerl::cli
