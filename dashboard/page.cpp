#include "dashboard/page.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>

#include "dashboard/svg.hpp"

namespace dancerl::dashboard {
namespace {

constexpr const char* kStyle = R"css(
body{font-family:system-ui,sans-serif;margin:0;color:#222;background:#f6f6f4}
header{background:#223;color:#fff;padding:10px 18px}header h1{display:inline;font-size:20px;margin-right:16px}
header span{font-size:13px;color:#ccd}main{padding:8px 18px 30px}
h2{margin:18px 0 6px}h3{margin:18px 0 6px;font-size:16px}
table{border-collapse:collapse;background:#fff;font-size:13px}
td,th{border:1px solid #ddd;padding:3px 8px;text-align:left}td.n{text-align:right;font-variant-numeric:tabular-nums}
tr.sel{background:#eef4ff}.charts{display:flex;flex-wrap:wrap;gap:10px}
svg.chart{border:1px solid #ddd;background:#fff}svg .t{font-size:12px;font-weight:600}svg .l{font-size:10px;fill:#555}
.note{color:#666;font-size:13px}.better{color:#176b1f}.worse{color:#a11}
)css";

// Refreshes <main id="content"> from /content with the page's own query string.
constexpr const char* kScript = R"js(
(function () {
  var status = document.getElementById('status');
  function refresh() {
    fetch('content' + window.location.search, {cache: 'no-store'}).then(function (r) {
      if (!r.ok) { status.textContent = 'refresh failed: HTTP ' + r.status; return null; }
      return r.text();
    }).then(function (html) {
      if (html === null) return;
      document.getElementById('content').innerHTML = html;
      status.textContent = 'refreshed ' + new Date().toLocaleTimeString();
    }, function () { status.textContent = 'the dashboard is not reachable'; });
  }
  window.setInterval(refresh, REFRESH_MS);
})();
)js";

std::string utc(double unix_s) {
  if (!std::isfinite(unix_s) || unix_s <= 0) return "-";
  const auto t = static_cast<std::time_t>(unix_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return text;
}

std::string cell(const std::string& text) {
  return "<td>" + escape_html(text) + "</td>";
}
std::string num(double v) {
  return "<td class=\"n\">" + short_number(v) + "</td>";
}
std::string num(int64_t v) {
  return "<td class=\"n\">" + std::to_string(v) + "</td>";
}

// "?run=ID" with the id percent-encoded.
std::string run_link(const std::string& run) {
  std::string query = "?run=";
  for (const unsigned char c : run) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.') {
      query += static_cast<char>(c);
    } else {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", c);
      query += hex;
    }
  }
  return query;
}

std::string runs_table(const DashboardData& data, const PageOptions& options) {
  std::string html =
      "<h2>Runs</h2><table id=\"runs\"><tr><th>run</th><th>started</th>"
      "<th>iterations</th><th>last version</th><th>samples (accepted)</th>"
      "<th>evaluations</th><th>processes</th></tr>";
  for (const auto& r : data.runs) {
    const bool shown = data.run && data.run->summary.run.run_id == r.run.run_id;
    if (!options.served && !shown) continue;  // the report is about its run alone
    const std::string name = escape_html(r.run.run_id);
    html +=
        std::string("<tr") + (shown ? " class=\"sel\"" : "") + "><td>" +
        (options.served ? "<a href=\"" + run_link(r.run.run_id) + "\">" + name + "</a>" : name) +
        "</td>" + cell(utc(r.run.started_unix_s)) + num(r.iterations) + num(r.last_version) +
        "<td class=\"n\">" + std::to_string(r.samples) + " (" + std::to_string(r.accepted_samples) +
        ")</td>" + num(r.evaluations) + num(r.actors) + "</tr>";
  }
  return html + "</table>";
}

std::string chart_grid(const std::string& id, const std::vector<Chart>& charts, const char* empty) {
  if (charts.empty()) return "<p class=\"note\">" + std::string(empty) + "</p>";
  std::string html = "<div class=\"charts\" id=\"" + id + "\">";
  for (const Chart& c : charts) html += line_chart(c.metric, c.title, c.points);
  return html + "</div>";
}

// Lower is better for these (penetration, foot skating, distance to the data); higher for
// the rewards, beat alignment, diversity; magnitude has no better side (freezing is low).
const char* direction(const std::string& metric) {
  for (const char* lower : {"penetration_rate", "pfc", "fgd", "fid_k", "fid_g", "fall_rate",
                            "mean_residual_force", "max_residual_force", "self_contact_force"})
    if (metric == lower) return "lower";
  for (const char* higher :
       {"mean_r_imit", "mean_r_anti", "mean_r_policy", "bas", "div_k", "div_g"})
    if (metric == higher) return "higher";
  return "";
}

std::string base_vs_last_table(const BaseVsLast& t) {
  std::string html = "<h3>Base against last (held-out, " + std::to_string(t.samples) +
                     " samples)</h3><table id=\"base-vs-last\"><tr><th>metric</th><th>v" +
                     std::to_string(t.first_version) + "</th><th>v" +
                     std::to_string(t.last_version) + "</th><th>change</th></tr>";
  for (const TableRow& row : t.rows) {
    const double change = row.first != 0 && std::isfinite(row.first) && std::isfinite(row.last)
                              ? 100.0 * (row.last - row.first) / std::abs(row.first)
                              : std::nan("");
    const std::string better = direction(row.metric);
    std::string cls;
    if (!better.empty() && std::isfinite(change) && change != 0)
      cls = (change < 0) == (better == "lower") ? " better" : " worse";
    char text[32];
    std::snprintf(text, sizeof text, "%+.1f%%", change);
    html += "<tr>" + cell(row.metric) + num(row.first) + num(row.last) + "<td class=\"n" + cls +
            "\">" + (std::isfinite(change) ? text : "-") + "</td></tr>";
  }
  return html + "</table>";
}

std::string params_and_processes(const RunDetail& run) {
  std::string html = "<h3>Parameters</h3>";
  if (run.summary.run.params.empty()) {
    html += "<p class=\"note\">none recorded (the learner's run record has not arrived)</p>";
  } else {
    html += "<table id=\"params\">";
    for (const auto& [key, value] : run.summary.run.params)
      html += "<tr>" + cell(key) + cell(value) + "</tr>";
    html += "</table>";
  }
  html += "<h3>Processes the evaluator saw</h3>";
  if (run.actors.empty()) return html + "<p class=\"note\">none</p>";
  html +=
      "<table id=\"processes\"><tr><th>process</th><th>role</th><th>host</th><th>first seen</th>"
      "<th>last seen</th><th>samples</th></tr>";
  for (const auto& a : run.actors)
    html += "<tr>" + cell(a.actor_id) + cell(a.role) + cell(a.host) +
            cell(utc(a.first_seen_unix_s)) + cell(utc(a.last_seen_unix_s)) + num(a.samples) +
            "</tr>";
  return html + "</table>";
}

std::string live_view(const LiveView& live) {
  const monitor::Snapshot& s = live.snapshot;
  std::string html = "<h2>Live: DDS domain " + std::to_string(live.domain) +
                     "</h2><p class=\"note\">" + std::to_string(s.participants.size()) +
                     " participants, " + std::to_string(s.stale) + " stale; listening for " +
                     short_number(live.listened_s) + " s</p>";
  html +=
      "<table id=\"live\"><tr><th>participant</th><th>role</th><th>host</th><th>run</th>"
      "<th>state</th><th>weights version</th><th>heartbeat age (s)</th><th>samples/s</th>"
      "<th>published</th></tr>";
  for (const auto& p : s.participants) {
    std::string rate = "-", published = "-";
    for (const auto& a : s.actors)
      if (a.id == p.id) {
        rate = a.samples_per_s ? short_number(*a.samples_per_s) : "-";
        published = std::to_string(a.published);
      }
    html += std::string("<tr") + (p.stale ? " class=\"worse\"" : "") + ">" + cell(p.id) +
            cell(p.role) + cell(p.host) + cell(p.run_id) + cell(p.state) + num(p.weights_version) +
            num(p.heartbeat_age_s) + "<td class=\"n\">" + rate + "</td><td class=\"n\">" +
            published + "</td></tr>";
  }
  html += "</table>";
  for (const auto& l : s.learners)
    html += "<p class=\"note\">learner " + escape_html(l.id) + ": version " +
            std::to_string(l.version) + ", collected " +
            (l.collected ? std::to_string(*l.collected) : std::string("-")) + " of " +
            (l.needed ? std::to_string(*l.needed) : std::string("-")) + ", mean r_imit " +
            (l.mean_r_imit ? short_number(*l.mean_r_imit) : std::string("-")) + "</p>";
  return html;
}

}  // namespace

std::string render_content(const DashboardData& data, const PageOptions& options) {
  std::string html;
  if (options.live) html += live_view(*options.live);
  html += runs_table(data, options);
  if (!data.run) return html + "<p class=\"note\">The database holds no run yet.</p>";
  const RunDetail& run = *data.run;
  html += "<h2 id=\"run\">Run " + escape_html(run.summary.run.run_id) + "</h2>";
  if (!options.video.empty())
    html += "<p>Video: <a href=\"" + escape_html(options.video) + "\">" +
            escape_html(options.video) + "</a></p>";
  html += "<h3>Training, per weights version</h3>" +
          chart_grid("training", run.training, "no iteration recorded yet");
  html += "<h3>Held-out evaluation over versions</h3>" +
          chart_grid("evaluation", run.evaluation, "no evaluation recorded yet");
  if (run.base_vs_last) html += base_vs_last_table(*run.base_vs_last);
  return html + params_and_processes(run);
}

std::string render_page(const DashboardData& data, const PageOptions& options) {
  const std::string title =
      "dancerl" + (data.run ? ": " + escape_html(data.run->summary.run.run_id) : std::string());
  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      "<meta name=\"viewport\" content=\"width=device-width\">"
      "<link rel=\"icon\" href=\"data:,\"><title>" +
      title + "</title><style>" + kStyle + "</style></head><body><header><h1>dancerl</h1><span>" +
      escape_html(data.db_path) + " &middot; read " + utc(data.read_unix_s) +
      " &middot; <span id=\"status\">" + (options.served ? "live, read-only" : "report") +
      "</span></span></header>"
      "<main id=\"content\">" +
      render_content(data, options) + "</main>";
  if (options.served) {
    std::string script = kScript;
    script.replace(script.find("REFRESH_MS"), 10, std::to_string(options.refresh_s * 1000));
    html += "<script>" + script + "</script>";
  }
  return html + "</body></html>\n";
}

}  // namespace dancerl::dashboard
