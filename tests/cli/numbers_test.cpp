// Number options: CLI11 alone reads "nan" and "inf" as numbers (and a range check compares
// false with NaN), "010" as octal and "0x10" as hex, clamps an overflow, and wraps "-1" in an
// unsigned option. cli::check_values puts one check in front of every FLOAT, INT and UINT
// option. First the check itself and its place before an option's own checks; then the real
// binary: every such option of every command, found from the commands' --help, given a value
// that must be refused (nan, 010, -1), answers with one line naming the option, exit code 1.

#include <gtest/gtest.h>

#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl {
namespace {

using cli::number_problem;

TEST(CliNumbers, FloatsMustBeFiniteNumbers) {
  for (const char* ok : {"0", "-0.5", "1e-05", "3", "1E3", "0.25"})
    EXPECT_EQ(number_problem("FLOAT", ok), "") << ok;
  EXPECT_EQ(number_problem("FLOAT", "nan"), "must be a finite number, got 'nan'");
  EXPECT_EQ(number_problem("FLOAT", "-inf"), "must be a finite number, got '-inf'");
  EXPECT_EQ(number_problem("FLOAT", "1e999"), "must be a finite number, got '1e999'");
  EXPECT_EQ(number_problem("FLOAT", "abc"), "must be a number, got 'abc'");
  EXPECT_EQ(number_problem("FLOAT", "0.5x"), "must be a number, got '0.5x'");
  EXPECT_EQ(number_problem("FLOAT", ""), "must be a number, got ''");
}

TEST(CliNumbers, IntegersMustBePlainDecimal) {
  for (const char* ok : {"0", "7", "-3", "4096", "9223372036854775807"})
    EXPECT_EQ(number_problem("INT", ok), "") << ok;
  EXPECT_EQ(number_problem("UINT", "18446744073709551615"), "");
  EXPECT_NE(number_problem("INT", "010").find("without a leading 0"), std::string::npos);
  EXPECT_NE(number_problem("INT", "-08").find("without a leading 0"), std::string::npos);
  EXPECT_EQ(number_problem("INT", "0x10"), "must be a whole number in decimal, got '0x10'");
  EXPECT_EQ(number_problem("INT", "1.5"), "must be a whole number in decimal, got '1.5'");
  EXPECT_EQ(number_problem("INT", "-"), "must be a whole number in decimal, got '-'");
  EXPECT_EQ(number_problem("INT", "9223372036854775808"),
            "is out of range, got '9223372036854775808'");
  EXPECT_EQ(number_problem("UINT", "-1"), "must be a whole number >= 0, got '-1'");
  EXPECT_EQ(number_problem("UINT", "99999999999999999999"),
            "is out of range, got '99999999999999999999'");
  EXPECT_EQ(number_problem("TEXT", "nan"), "");  // not a number option
}

// The check runs before the option's own (CLI11's range would say "not in range" of "abc"
// and let NaN through) and leaves flags, text options and good values alone; --out must not be
// empty.
TEST(CliNumbers, TheCheckComesBeforeTheOptionsOwn) {
  EXPECT_EQ(cli::range(1e-8, 0.1).get_description(), "FLOAT in [1e-08 - 0.1]");
  EXPECT_EQ(cli::range(1, 256).get_description(), "INT in [1 - 256]");
  auto parse = [](std::vector<std::string> args) -> std::string {
    CLI::App app;
    double x = 0;
    int n = 0;
    uint64_t u = 0;
    std::string text;
    bool flag = false;
    auto* sub = app.add_subcommand("sub");
    sub->add_option("--x", x)->check(cli::range(0.0, 1.0));
    sub->add_option("--n", n);
    sub->add_option("--u", u);
    sub->add_option("--text", text);
    std::string out;
    sub->add_option("--out", out);
    sub->add_flag("--flag", flag);
    cli::check_values(app);
    std::vector<std::string> argv = {"dancerl"};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> p;
    for (std::string& a : argv) p.push_back(a.data());
    try {
      app.parse(static_cast<int>(p.size()), p.data());
    } catch (const CLI::ParseError& e) {
      return e.what();
    }
    return "ok " + std::to_string(x) + " " + std::to_string(n) + " " + std::to_string(u);
  };
  EXPECT_EQ(parse({"sub", "--x", "nan"}), "--x: must be a finite number, got 'nan'");
  EXPECT_EQ(parse({"sub", "--x", "abc"}), "--x: must be a number, got 'abc'");
  EXPECT_EQ(parse({"sub", "--x", "2"}), "--x: must be in [0, 1], got '2'");
  EXPECT_NE(parse({"sub", "--n", "010"}).find("--n: must be a whole number in decimal without"),
            std::string::npos);
  EXPECT_EQ(parse({"sub", "--u", "-1"}), "--u: must be a whole number >= 0, got '-1'");
  EXPECT_EQ(parse({"sub", "--out", ""}), "--out: must name a file or folder, got ''");
  EXPECT_EQ(parse({"sub", "--text", ""}), "ok 0.000000 0 0");
  EXPECT_EQ(parse({"sub", "--x", "0.5", "--n", "-10", "--u", "8", "--text", "nan", "--flag"}),
            "ok 0.500000 -10 8");
}

// The commands below `dancerl ARGS` (from the "Subcommands:" part of its --help), and the
// number options of the command itself as (flag, type).
struct HelpPage {
  std::vector<std::string> subcommands;
  std::vector<std::pair<std::string, std::string>> numbers;
};

HelpPage help_page(const std::string& command) {
  HelpPage page;
  const auto r = testing::run_dancerl(command + " --help");
  EXPECT_EQ(r.exit_code, 0) << command << ": " << r.output;
  std::istringstream lines(r.output);
  std::string line;
  bool in_subcommands = false;
  const std::regex option(R"(^\s+(?:-\w,)?(--[\w-]+)\s+(FLOAT|INT|UINT)\b)");
  const std::regex sub(R"(^  ([a-z][\w-]*)\s{2,})");
  std::smatch m;
  while (std::getline(lines, line)) {
    if (line.starts_with("Subcommands:")) {
      in_subcommands = true;
      continue;
    }
    if (!line.starts_with(" ")) in_subcommands = false;
    if (in_subcommands && std::regex_search(line, m, sub)) page.subcommands.push_back(m[1]);
    if (!in_subcommands && std::regex_search(line, m, option))
      page.numbers.emplace_back(m[1], m[2]);
  }
  return page;
}

TEST(CliNumbers, EveryNumberOptionOfEveryCommandRefusesWhatItCannotMean) {
  std::vector<std::string> commands = {""};
  int checked = 0;
  for (size_t i = 0; i < commands.size(); ++i) {
    const HelpPage page = help_page(commands[i]);
    for (const std::string& s : page.subcommands)
      commands.push_back(commands[i].empty() ? s : commands[i] + " " + s);
    for (const auto& [flag, type] : page.numbers) {
      const std::string value = type == "FLOAT" ? "nan" : type == "UINT" ? "-1" : "010";
      const auto r = testing::run_dancerl(commands[i] + " " + flag + " " + value);
      const std::string expected = "dancerl: error: " + flag + ": must be ";
      EXPECT_EQ(r.exit_code, 1) << commands[i] << " " << flag << " " << value << ": " << r.output;
      EXPECT_TRUE(r.output.starts_with(expected))
          << commands[i] << " " << flag << " " << value << ": " << r.output;
      EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << "one line: " << r.output;
      ++checked;
    }
  }
  EXPECT_GT(commands.size(), 30u);
  EXPECT_GT(checked, 100);
}

// Bounds an option has of its own are said at parse time, with the option and the value.
TEST(CliNumbers, BoundsAreSaidWithTheOptionAndTheValue) {
  const std::string generate = "generate --ckpt none.ckpt --music none.wav --out x.motion ";
  for (const auto& [args, line] : std::vector<std::pair<std::string, std::string>>{
           {generate + "--steps 0", "--steps: must be >= 1, got '0'"},
           {generate + "--guidance -1", "--guidance: must be >= 0, got '-1'"},
           {generate + "--seconds -2", "--seconds: must be >= 0, got '-2'"},
           {"actor --max-samples -1", "--max-samples: must be >= 0, got '-1'"},
           {"policy train --lr 1e-9", "--lr: must be in [1e-08, 0.1], got '1e-9'"}}) {
    const auto r = testing::run_dancerl(args);
    EXPECT_EQ(r.exit_code, 1) << args << ": " << r.output;
    EXPECT_EQ(r.output, "dancerl: error: " + line + " (dancerl --help)\n") << args;
  }
}

}  // namespace
}  // namespace dancerl
