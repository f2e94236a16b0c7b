#pragma once
// The dashboard's page, one HTML document: the runs, the shown run's training curves and
// held-out evaluations (inline SVG, dashboard/svg.hpp), the base-vs-last table, its
// parameters and processes and, when given, the live participants on a DDS domain. The
// same page is served by `dancerl dashboard` (refreshing its content every few seconds)
// and written by `dancerl report` as one self-contained file (no script, nothing linked
// but the video named by --video).

#include <optional>
#include <string>

#include "dashboard/data.hpp"
#include "monitor/snapshot.hpp"

namespace dancerl::dashboard {

struct LiveView {
  int domain = 0;
  double listened_s = 0;
  monitor::Snapshot snapshot;
};

struct PageOptions {
  bool served = false;  // true: the runs link to each other and the content refreshes
  int refresh_s = 5;    // served only
  std::string video;    // a video to link (the report's side-by-side clip); empty: none
  std::optional<LiveView> live;
};

// The whole document.
std::string render_page(const DashboardData& data, const PageOptions& options);
// What the served page's script puts into <main id="content"> on each refresh.
std::string render_content(const DashboardData& data, const PageOptions& options);

}  // namespace dancerl::dashboard
