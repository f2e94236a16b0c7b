#include "cli/command.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "core/common/number.hpp"

namespace dancerl::cli {
namespace {
int g_exit_code = 0;

// "music features": the subcommand path below the executable.
std::string command_path(const CLI::App* command) {
  std::string path = command->get_name();
  for (const CLI::App* p = command->get_parent(); p != nullptr && p->get_parent() != nullptr; p = p->get_parent())
    path = p->get_name() + " " + path;
  return path;
}
}  // namespace

void on_run(CLI::App* command, Body body) {
  command->callback([command, body = std::move(body)] {
    try {
      g_exit_code = body();
    } catch (const std::exception& e) {
      g_exit_code = report(Error{command_path(command) + ": unexpected failure: " + e.what()});
    }
  });
}

int exit_code() { return g_exit_code; }

int report(const Error& error) {
  std::fprintf(stderr, "dancerl: error: %s\n", error.message.c_str());
  return 1;
}

Status check_readable_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return fail_file(path, std::string("cannot open: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) return fail_file(path, "is a directory, not a file");
  if (!S_ISREG(st.st_mode))
    return fail_file(path, "not a regular file (a FIFO, socket or device is not read)");
  if (::access(path.c_str(), R_OK) != 0)
    return fail_file(path, std::string("cannot be read: ") + std::strerror(errno));
  if (st.st_size == 0) return fail_file(path, "empty file");
  return {};
}

Status check_readable_dir(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return fail_file(path, std::string("cannot open: ") + std::strerror(errno));
  if (!S_ISDIR(st.st_mode)) return fail_file(path, "not a directory");
  if (::access(path.c_str(), R_OK | X_OK) != 0)
    return fail_file(path, std::string("cannot be read: ") + std::strerror(errno));
  return {};
}

// The message of the last check that failed, so that a parse error it caused is printed as
// the check said it ("PATH: what is wrong"), without CLI11's option name before it.
static std::string g_check_failure;

// A check for CLI11. A path that is not there passes: each command's own loader says so in
// its words ("no such file", "cannot open", with what it expected).
static CLI::Validator path_check(Status (*check)(const std::string&), const char* kind,
                                 const char* name) {
  return CLI::Validator(
      [check](std::string& path) {
        struct stat st {};
        if (::stat(path.c_str(), &st) != 0 && errno == ENOENT) return std::string();
        const Status ok = check(path);
        if (ok) return std::string();
        g_check_failure = ok.error().message;
        return ok.error().message;
      },
      kind, name);
}

namespace {
// `text` read as a double by from_chars (no '+', no spaces), its error, and whether all of
// the text was read.
struct ParsedNumber {
  double value = 0;
  std::errc ec{};
  bool whole = false;
};
ParsedNumber parse_number(std::string_view text) {
  ParsedNumber n;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), n.value);
  n.ec = ec;
  n.whole = ec == std::errc() && end == text.data() + text.size();
  return n;
}

// A check of a number option's value against `outside` (a message when it is outside, else
// ""); text that is not a number is said to be so.
CLI::Validator number_check(std::function<std::string(double)> outside, std::string description,
                            std::string name) {
  return CLI::Validator(
      [outside = std::move(outside)](std::string& text) -> std::string {
        const ParsedNumber n = parse_number(text);
        if (!n.whole) return "must be a number, got '" + text + "'";
        const std::string problem = outside(n.value);
        return problem.empty() ? problem : problem + ", got '" + text + "'";
      },
      std::move(description), std::move(name));
}

CLI::Validator bound(double min, bool inclusive) {
  return number_check(
      [min, inclusive](double v) -> std::string {
        if (inclusive ? v >= min : v > min) return {};
        return std::string(inclusive ? "must be >= " : "must be > ") + shortest_number(min);
      },
      "", "bound");
}
}  // namespace

CLI::Validator bounded(double min, double max, std::string description) {
  return number_check(
      [min, max](double v) -> std::string {
        if (v >= min && v <= max) return {};
        return "must be in [" + shortest_number(min) + ", " + shortest_number(max) + "]";
      },
      std::move(description), "range");
}

CLI::Validator at_least(double min) { return bound(min, true); }
CLI::Validator greater_than(double min) { return bound(min, false); }

CLI::Validator readable_file() {
  return path_check(check_readable_file, "FILE", "readable file");
}

CLI::Validator readable_dir() {
  return path_check(check_readable_dir, "DIR", "readable folder");
}

std::string number_problem(std::string_view kind, std::string_view text) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  const std::string shown = "'" + std::string(text) + "'";
  if (kind == "FLOAT") {
    const ParsedNumber n = parse_number(text);
    if (n.ec == std::errc::result_out_of_range) return "must be a finite number, got " + shown;
    if (!n.whole) return "must be a number, got " + shown;
    if (!std::isfinite(n.value)) return "must be a finite number, got " + shown;
    return {};
  }
  if (kind != "INT" && kind != "UINT") return {};
  const std::string_view digits = text.starts_with('-') ? text.substr(1) : text;
  const bool is_decimal = !digits.empty() && std::all_of(digits.begin(), digits.end(), [](char c) {
    return c >= '0' && c <= '9';
  });
  if (!is_decimal) return "must be a whole number in decimal, got " + shown;
  if (digits.size() > 1 && digits.front() == '0')
    return "must be a whole number in decimal without a leading 0 (which would read as "
           "octal), got " + shown;
  std::errc ec{};
  if (kind == "UINT") {
    if (text.starts_with('-')) return "must be a whole number >= 0, got " + shown;
    uint64_t value = 0;
    ec = std::from_chars(first, last, value).ec;
  } else {
    int64_t value = 0;
    ec = std::from_chars(first, last, value).ec;
  }
  if (ec == std::errc::result_out_of_range) return "is out of range, got " + shown;
  return {};
}

void check_values(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) {
    if (option->get_type_size_max() == 0) continue;  // a flag: no value of its own
    if (option->check_lname("out"))
      option->transform(CLI::Validator(
          [](std::string& text) {
            return text.empty() ? std::string("must name a file or folder, got ''") : std::string();
          },
          "", "not empty"));
    std::string kind = option->get_type_name();
    if (const size_t colon = kind.find(':'); colon != std::string::npos) kind.resize(colon);
    if (kind != "FLOAT" && kind != "INT" && kind != "UINT") continue;
    // A transform runs before the option's own checks (a range check would otherwise say
    // "not in range" of "abc"); it leaves the text as it is and has no help text of its own.
    option->transform(CLI::Validator(
        [kind](std::string& text) { return number_problem(kind, text); }, "", "number"));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) check_values(*sub);
}

int parse_and_run(CLI::App& app, int argc, char** argv) {
  check_values(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ValidationError& e) {
    const std::string message = e.what();
    if (!g_check_failure.empty() && message.ends_with(g_check_failure))
      return report(Error{g_check_failure});
    return report(Error{message + " (dancerl --help)"});
  } catch (const CLI::ParseError& e) {
    std::string message = e.what();
    if (const size_t end = message.find('\n'); end != std::string::npos) message.resize(end);
    return report(Error{message + " (dancerl --help)"});
  }
  return exit_code();
}

}  // namespace dancerl::cli
