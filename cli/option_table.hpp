#pragma once
// A role's flags, each declared once: its name, the field of the role's options struct it
// sets, its help and its checks. The same table declares the flags on a CLI11 command
// (`dancerl learner`, or the subset `launch local` passes on) and turns a filled struct back
// into the arguments of a child process (`launch local` starting its learner), so the two
// cannot drift apart: parsing the arguments of argv(o) gives o again.

#include <CLI/CLI.hpp>
#include <functional>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "cli/security_options.hpp"
#include "core/common/number.hpp"

namespace dancerl::cli {

// Whether --help shows the option's default.
enum class ShowDefault { kYes, kNo };

template <class Options>
class OptionTable {
 public:
  using Check = std::function<void(CLI::Option*)>;

  // `--name VALUE` setting `member` (`names` in CLI11's spelling, "-v,--verbose" too); `check`
  // adds CLI11 checks (a range, the allowed words, required()).
  template <class T>
  OptionTable& option(std::string names, T Options::*member, std::string help,
                      ShowDefault shown = ShowDefault::kYes, Check check = {}) {
    const std::string flag = long_name(names);
    entries_.push_back({flag,
                        [=](CLI::App* command, Options& o) {
                          CLI::Option* option = command->add_option(names, o.*member, help);
                          if (check) check(option);
                          if (shown == ShowDefault::kYes) option->capture_default_str();
                        },
                        [=](const Options& o, std::vector<std::string>& args) {
                          if (o.*member == Options{}.*member)
                            return;  // the child's default already
                          args.push_back(flag + "=" + text(o.*member));
                        }});
    return *this;
  }

  // `--name VALUE` setting the field `inner` of the struct `outer` of the options.
  template <class Outer, class T>
  OptionTable& option(std::string names, Outer Options::*outer, T Outer::*inner, std::string help,
                      ShowDefault shown = ShowDefault::kYes, Check check = {}) {
    const std::string flag = long_name(names);
    entries_.push_back({flag,
                        [=](CLI::App* command, Options& o) {
                          CLI::Option* option = command->add_option(names, (o.*outer).*inner, help);
                          if (check) check(option);
                          if (shown == ShowDefault::kYes) option->capture_default_str();
                        },
                        [=](const Options& o, std::vector<std::string>& args) {
                          if ((o.*outer).*inner == (Options{}.*outer).*inner)
                            return;  // the child's default already
                          args.push_back(flag + "=" + text((o.*outer).*inner));
                        }});
    return *this;
  }
  // A switch: `--name` sets `member` to true.
  OptionTable& flag(std::string names, bool Options::*member, std::string help) {
    const std::string flag = long_name(names);
    entries_.push_back(
        {flag, [=](CLI::App* command, Options& o) { command->add_flag(names, o.*member, help); },
         [=](const Options& o, std::vector<std::string>& args) {
           if (o.*member) args.push_back(flag);
         }});
    return *this;
  }

  // `--secure DIR [--identity NAME]` (security_options.hpp), `identity` the role's default
  // identity in the folder ("actor", "learner", ...).
  OptionTable& security(bus::SecurityOptions Options::*member, std::string identity) {
    entries_.push_back(
        {"--secure",
         [=](CLI::App* command, Options& o) { add_security_options(command, o.*member, identity); },
         [=](const Options& o, std::vector<std::string>& args) {
           const bus::SecurityOptions& security = o.*member;
           if (!security.dir.empty()) args.push_back("--secure=" + security.dir);
           if (!security.identity.empty() && security.identity != identity)
             args.push_back("--identity=" + security.identity);
         }});
    return *this;
  }

  // Declares the flags on `command`, bound to `options`: every one, or those named in `only`
  // ("--lr", ...).
  void declare(CLI::App* command, Options& options, const std::set<std::string>& only = {}) const {
    for (const Entry& e : entries_)
      if (only.empty() || only.count(e.flag)) e.declare(command, options);
  }

  // The arguments that give a child process `options`: "--name=VALUE" for every option whose
  // value is not the default of Options{}, "--name" for a switch that is on, in the table's
  // order. Doubles are written in their shortest exact form (shortest_number).
  std::vector<std::string> argv(const Options& options) const {
    std::vector<std::string> args;
    for (const Entry& e : entries_) e.render(options, args);
    return args;
  }

  // Every flag's long name, in the table's order.
  std::vector<std::string> flags() const {
    std::vector<std::string> out;
    for (const Entry& e : entries_) out.push_back(e.flag);
    return out;
  }

 private:
  struct Entry {
    std::string flag;  // "--lr"
    std::function<void(CLI::App*, Options&)> declare;
    std::function<void(const Options&, std::vector<std::string>&)> render;
  };

  // "--verbose" of "-v,--verbose".
  static std::string long_name(const std::string& names) {
    const size_t comma = names.rfind(',');
    return comma == std::string::npos ? names : names.substr(comma + 1);
  }

  template <class T>
  static std::string text(const T& value) {
    if constexpr (std::is_same_v<T, std::string>)
      return value;
    else if constexpr (std::is_floating_point_v<T>)
      return shortest_number(value);
    else
      return std::to_string(value);
  }

  std::vector<Entry> entries_;
};

}  // namespace dancerl::cli
