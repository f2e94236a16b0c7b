// `dancerl monitor` (a live view of a run on a DDS domain) and `dancerl topics` (every
// topic with its type and QoS). The work is in monitor/.

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>

#include "cli/command.hpp"
#include "cli/security_options.hpp"
#include "idl/wire/wire.hpp"
#include "monitor/listener.hpp"
#include "monitor/snapshot.hpp"
#include "monitor/topics.hpp"
#include "monitor/view.hpp"

namespace dancerl::cli {
namespace {

std::atomic<bool> g_monitor_stop{false};
extern "C" void on_monitor_signal(int) {
  g_monitor_stop.store(true);
}

struct MonitorOptions {
  int domain = 0;
  bool once = false;
  bool json = false;
  double listen_s = 5;    // --once: how long to listen before the snapshot
  double interval_s = 1;  // live: refresh period
  double window_s = 10;   // live: rates over this many seconds
  double stale_after_s = 5;
  bool heartbeat = true;
  bus::SecurityOptions security;
};

void print(const std::string& text) {
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fflush(stdout);
}

int run_monitor(const MonitorOptions& o) {
  struct sigaction action {};
  action.sa_handler = on_monitor_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  // Durable samples older than the monitor's start are history, not traffic.
  const double joined_s = wire::unix_now();
  auto listener = monitor::Listener::create(
      {.domain = o.domain, .heartbeat = o.heartbeat, .security = o.security}, joined_s);
  if (!listener) return report(listener.error());
  // Listening starts once the participant exists (creating it can take a second or two).
  const double started_s = wire::unix_now();
  monitor::MonitorConfig config{.window_s = o.once ? o.listen_s : o.window_s,
                                .stale_after_s = o.stale_after_s};
  monitor::Tracker tracker(config, started_s);

  const bool tty = isatty(STDOUT_FILENO) == 1;
  auto show = [&](double now_s) {
    const monitor::Snapshot snap = tracker.snapshot(now_s);
    const monitor::ViewHeader header{.domain = o.domain, .listened_s = now_s - started_s};
    if (o.json) {
      print(monitor::to_json(snap, header).dump() + "\n");
    } else if (o.once || !tty) {
      print(monitor::view_text(snap, header) + (o.once ? "" : "\n"));
    } else {
      // Home, the view, then clear whatever an older, longer view left below it.
      print("\x1b[H" + monitor::view_text(snap, header) + "\x1b[J");
    }
  };

  if (!o.once && !o.json && tty) print("\x1b[2J");
  double next_show_s = started_s + (o.once ? o.listen_s : std::min(o.interval_s, 0.5));
  while (!g_monitor_stop.load()) {
    const double now_s = wire::unix_now();
    (*listener)->poll(tracker, now_s);
    if (now_s >= next_show_s) {
      show(now_s);
      if (o.once) return 0;
      next_show_s = now_s + o.interval_s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // Interrupted: --once still prints what it heard; the live view leaves the screen as is.
  if (o.once) show(wire::unix_now());
  return 0;
}

}  // namespace

void add_monitor_commands(CLI::App& app) {
  auto o = std::make_shared<MonitorOptions>();
  CLI::App* cmd = app.add_subcommand(
      "monitor",
      "A live view of a run: every participant by role and host; per actor its weights version, "
      "samples/s, heartbeat age and rejected samples; the learner's iteration, samples collected "
      "of "
      "needed and mean rewards; per topic messages/s and bytes/s; stale and invalid counts. "
      "Refreshes "
      "in place on a terminal, prints plain snapshots otherwise; Ctrl-C ends it");
  cmd->add_option("--domain", o->domain, "DDS domain")
      ->capture_default_str()
      ->check(cli::range(0, 232));
  cmd->add_flag("--once", o->once,
                "Listen --listen seconds, print one snapshot and exit (for scripts)");
  cmd->add_flag("--json", o->json, "JSON: one object (--once) or one object per line per refresh");
  cmd->add_option("--listen", o->listen_s, "With --once: seconds to listen before the snapshot")
      ->capture_default_str()
      ->check(cli::range(0.1, 3600.0));
  cmd->add_option("--interval", o->interval_s, "Seconds between refreshes of the live view")
      ->capture_default_str()
      ->check(cli::range(0.1, 3600.0));
  cmd->add_option("--window", o->window_s,
                  "Rates are taken over the last this many seconds (live view)")
      ->capture_default_str()
      ->check(cli::range(1.0, 3600.0));
  cmd->add_option("--stale-after", o->stale_after_s,
                  "A heartbeat older than this many seconds is stale")
      ->capture_default_str()
      ->check(cli::range(0.1, 3600.0));
  cmd->add_flag("!--no-heartbeat", o->heartbeat, "Do not announce this monitor on dancerl/status");
  add_security_options(cmd, o->security, "monitor");
  on_run(cmd, [o] { return run_monitor(*o); });

  auto json = std::make_shared<bool>(false);
  CLI::App* topics = app.add_subcommand(
      "topics",
      "Every DDS topic with its type, writers and readers, and the QoS of the profiles the roles "
      "use "
      "(read from the Fast DDS XML profiles in force: built in, or $DANCERL_PROFILES)");
  topics->add_flag("--json", *json, "One JSON array");
  on_run(topics, [json] {
    auto described = monitor::describe_topics();
    if (!described) return report(described.error());
    print(*json ? monitor::topics_json(*described).dump(2) + "\n"
                : monitor::topics_text(*described));
    return 0;
  });
}

}  // namespace dancerl::cli
