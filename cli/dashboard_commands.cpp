// `dancerl dashboard --db FILE [--domain D] [--port P] [--host H]`: a local, read-only web
// page of the metrics database (and, with a domain, of the live participants), refreshing
// while a run goes on; `dancerl report --db FILE --run RUN --out report.html`: the same
// page as one self-contained file. The work is in dashboard/.

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "core/common/binary_io.hpp"
#include "dashboard/page.hpp"
#include "dashboard/server.hpp"

namespace dancerl::cli {
namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_dashboard_stop{false};
extern "C" void on_dashboard_signal(int) {
  g_dashboard_stop.store(true);
}

struct DashboardArgs {
  dashboard::ServerOptions server;
  int domain = -1;  // -1: no live view
};

int run_dashboard(DashboardArgs args) {
  if (args.domain >= 0) args.server.domain = args.domain;
  auto server = dashboard::Server::create(args.server);
  if (!server) return report(Error{"dashboard: " + server.error().message});
  struct sigaction action {};
  action.sa_handler = on_dashboard_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  const std::string& host = args.server.host;
  if (host != "127.0.0.1" && host != "localhost" && host != "::1")
    std::fprintf(stderr,
                 "dancerl: warning: dashboard: listening on %s, reachable from other "
                 "machines\n",
                 host.c_str());
  std::printf("dashboard: http://%s:%d/ (%s, read-only%s); Ctrl-C stops\n",
              host.find(':') != std::string::npos ? ("[" + host + "]").c_str() : host.c_str(),
              (*server)->port(), args.server.db.c_str(),
              args.server.domain
                  ? (", live DDS domain " + std::to_string(*args.server.domain)).c_str()
                  : "");
  std::fflush(stdout);
  if (auto ok = (*server)->run(g_dashboard_stop); !ok) return report(ok.error());
  return 0;
}

struct ReportArgs {
  std::string db, run, out, video;
};

// The video the report links: --video, else the first .mp4 beside the database (a run's
// folder, runs/RUN/), as a path relative to the report's folder.
std::string video_link(const ReportArgs& args) {
  std::error_code ec;
  std::string video = args.video;
  if (video.empty()) {
    std::vector<std::string> found;
    for (const auto& e : fs::directory_iterator(fs::absolute(args.db, ec).parent_path(), ec))
      if (e.path().extension() == ".mp4") found.push_back(e.path().string());
    std::sort(found.begin(), found.end());
    if (found.empty()) return {};
    video = found.front();
  }
  const fs::path base = fs::absolute(args.out, ec).parent_path();
  const fs::path relative = fs::relative(fs::absolute(video, ec), base, ec);
  return ec || relative.empty() ? video : relative.string();
}

int run_report(const ReportArgs& args) {
  if (args.run.empty()) return report(Error{"report: --run: the run to report"});
  const auto data = dashboard::read_dashboard(args.db, args.run);
  if (!data) return report(data.error());
  const std::string html =
      dashboard::render_page(*data, {.served = false, .video = video_link(args)});
  if (auto ok = write_file_atomic(args.out, std::as_bytes(std::span(html.data(), html.size())));
      !ok)
    return report(ok.error());
  const auto& run = *data->run;
  std::printf("%s: run %s, %zu training curves, %zu evaluation curves%s -> %s (%zu bytes)\n",
              args.db.c_str(), args.run.c_str(), run.training.size(), run.evaluation.size(),
              run.base_vs_last ? ", base against last" : "", args.out.c_str(), html.size());
  return 0;
}

}  // namespace

void add_dashboard_commands(CLI::App& app) {
  {
    auto a = std::make_shared<DashboardArgs>();
    CLI::App* cmd = app.add_subcommand(
        "dashboard",
        "A local, read-only web page of a metrics database: runs, training curves, held-out "
        "evaluations, base against last; with --domain the live participants");
    cmd->add_option("--db", a->server.db, "the metrics database (runs/RUN/metrics.db)")->required();
    cmd->add_option("--domain", a->domain, "DDS domain of a running launch: live participants")
        ->check(cli::range(0, 232));
    cmd->add_option("--port", a->server.port, "TCP port (0: any free one)")->capture_default_str();
    cmd->add_option("--host", a->server.host,
                    "address to listen on (another than 127.0.0.1 exposes the page)")
        ->capture_default_str();
    cmd->add_option("--refresh", a->server.refresh_s, "seconds between the page's refreshes")
        ->capture_default_str();
    on_run(cmd, [a] { return run_dashboard(*a); });
  }
  {
    auto a = std::make_shared<ReportArgs>();
    CLI::App* cmd = app.add_subcommand(
        "report", "The dashboard's page of one run as one self-contained HTML file");
    cmd->add_option("--db", a->db, "the metrics database")->required();
    cmd->add_option("--run", a->run, "the run")->required();
    cmd->add_option("--out", a->out, "the HTML file to write")->required();
    cmd->add_option("--video", a->video,
                    "a video to link (default: the first .mp4 beside the database)");
    on_run(cmd, [a] { return run_report(*a); });
  }
}

}  // namespace dancerl::cli
