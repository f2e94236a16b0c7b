// `dancerl query --db FILE runs | curve METRIC [--run R] | eval [--run R]` prints what the
// evaluator archived (a table, or --csv, or --json); `dancerl plot --db FILE --metric M
// [--metric M2 ...] [--run R ...] --out FILE.png` draws metrics over weights versions.
// Both open the database read-only: they never block or disturb a running evaluator.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "plot/plot.hpp"
#include "storage/metrics_store/store.hpp"

namespace dancerl::cli {
namespace {

using metrics_store::MetricsStore;
using Json = nlohmann::ordered_json;

enum class Format { kTable, kCsv, kJson };

std::string number(double value) {
  if (std::isnan(value)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

Json json_number(double value) {
  return std::isfinite(value) ? Json(value) : Json(nullptr);
}

std::string utc_time(double unix_s) {
  if (!std::isfinite(unix_s)) return "-";
  const std::time_t t = static_cast<std::time_t>(unix_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

// Rows of cells, printed as an aligned table (numbers to the right) or as CSV.
struct Table {
  std::vector<std::string> header;
  std::vector<bool> numeric;  // per column
  std::vector<std::vector<std::string>> rows;

  void print_text() const {
    std::vector<size_t> width(header.size());
    for (size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
    for (const auto& row : rows)
      for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    const auto print_row = [&](const std::vector<std::string>& row) {
      std::string line;
      for (size_t c = 0; c < row.size(); ++c) {
        const std::string pad(width[c] - row[c].size(), ' ');
        if (c > 0) line += "  ";
        line += numeric[c] ? pad + row[c] : row[c] + pad;
      }
      line.erase(line.find_last_not_of(' ') + 1);  // no trailing blanks
      std::printf("%s\n", line.c_str());
    };
    print_row(header);
    std::vector<std::string> rule;
    for (size_t w : width) rule.push_back(std::string(w, '-'));
    print_row(rule);
    for (const auto& row : rows) print_row(row);
  }

  void print_csv() const {
    const auto field = [](const std::string& s) {
      if (s.find_first_of(",\"\n") == std::string::npos) return s;
      std::string quoted = "\"";
      for (char ch : s) quoted += ch == '"' ? std::string("\"\"") : std::string(1, ch);
      return quoted + "\"";
    };
    const auto print_row = [&](const std::vector<std::string>& row) {
      std::string line;
      for (size_t c = 0; c < row.size(); ++c) line += (c ? "," : "") + field(row[c]);
      std::printf("%s\n", line.c_str());
    };
    print_row(header);
    for (const auto& row : rows) print_row(row);
  }

  void print(Format format) const { format == Format::kCsv ? print_csv() : print_text(); }
};

std::string join(const std::vector<std::string>& items, const std::string& separator) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? separator : "") + items[i];
  return out;
}

// Opens the database read-only and runs a command's reads and output inside one read
// transaction of it: the tables it reads one after another are of one moment even while an
// evaluator writes.
int with_snapshot(const std::string& db, const std::function<int(const MetricsStore&)>& command) {
  const auto store = MetricsStore::open(db, {.read_only = true});
  if (!store) return report(store.error());
  int rc = 0;
  if (auto s = store->read_together([&]() -> Status {
        rc = command(*store);
        return {};
      });
      !s)
    return report(s.error());
  return rc;
}

// The runs to show: the one asked for (which must exist), or every run.
Result<std::vector<std::string>> select_runs(const MetricsStore& store,
                                             const std::vector<std::string>& wanted) {
  const auto runs = store.runs();
  if (!runs) return std::unexpected(runs.error());
  std::vector<std::string> all;
  for (const auto& r : *runs) all.push_back(r.run.run_id);
  if (wanted.empty()) return all;
  for (const std::string& run : wanted)
    if (std::find(all.begin(), all.end(), run) == all.end())
      return fail_file(store.path(), "no run '" + run + "' (runs: " +
                                         (all.empty() ? "none" : join(all, ", ")) + ")");
  return wanted;
}

// The error for a metric with no values: says which names do have values.
Error no_values(const MetricsStore& store, const std::string& metric,
                const std::vector<std::string>& runs) {
  std::set<std::string> names;
  for (const std::string& run : runs)
    if (const auto listed = store.curve_names(run)) names.insert(listed->begin(), listed->end());
  std::string message = store.path() + ": no values of '" + metric + "' in " +
                        (runs.size() == 1 ? "run '" + runs[0] + "'" : "any run");
  message += names.empty()
                 ? " (nothing archived yet)"
                 : " (metrics with values: " +
                       join(std::vector<std::string>(names.begin(), names.end()), ", ") + ")";
  return Error{message};
}

int query_runs(const std::string& db, Format format) {
  return with_snapshot(db, [&](const MetricsStore& store) -> int {
    const auto runs = store.runs();
    if (!runs) return report(runs.error());
    if (format == Format::kJson) {
      Json out = Json::array();
      for (const auto& r : *runs) {
        Json params = Json::object();
        for (const auto& [key, value] : r.run.params) params[key] = value;
        out.push_back({{"run_id", r.run.run_id},
                       {"started_unix_s", json_number(r.run.started_unix_s)},
                       {"iterations", r.iterations},
                       {"last_version", r.last_version},
                       {"samples", r.samples},
                       {"accepted_samples", r.accepted_samples},
                       {"evaluations", r.evaluations},
                       {"actors", r.actors},
                       {"params", params}});
      }
      std::printf("%s\n", out.dump(2).c_str());
      return 0;
    }
    Table table;
    const bool csv = format == Format::kCsv;
    table.header = {"run_id",      csv ? "started_unix_s" : "started (UTC)",
                    "iterations",  "last_version",
                    "samples",     "accepted",
                    "evaluations", "actors",
                    "params"};
    table.numeric = {false, csv, true, true, true, true, true, true, false};
    for (const auto& r : *runs) {
      std::vector<std::string> params;
      for (const auto& [key, value] : r.run.params) params.push_back(key + "=" + value);
      table.rows.push_back(
          {r.run.run_id, csv ? number(r.run.started_unix_s) : utc_time(r.run.started_unix_s),
           std::to_string(r.iterations), std::to_string(r.last_version), std::to_string(r.samples),
           std::to_string(r.accepted_samples), std::to_string(r.evaluations),
           std::to_string(r.actors), join(params, csv ? ";" : " ")});
    }
    table.print(format);
    return 0;
  });
}

int query_curve(const std::string& db, const std::string& metric, const std::string& run,
                Format format) {
  return with_snapshot(db, [&](const MetricsStore& store) -> int {
    const auto runs =
        select_runs(store, run.empty() ? std::vector<std::string>{} : std::vector<std::string>{run});
    if (!runs) return report(runs.error());
    Table table;
    table.header = {"run_id", "version", metric, "count"};
    table.numeric = {false, true, true, true};
    Json out = Json::array();
    for (const std::string& r : *runs) {
      const auto points = store.curve(metric, r);
      if (!points) return report(points.error());
      for (const auto& p : *points) {
        table.rows.push_back(
            {r, std::to_string(p.version), number(p.value), std::to_string(p.count)});
        out.push_back({{"run_id", r},
                       {"version", p.version},
                       {"value", json_number(p.value)},
                       {"count", p.count}});
      }
    }
    if (table.rows.empty()) return report(no_values(store, metric, *runs));
    if (format == Format::kJson)
      std::printf("%s\n", out.dump(2).c_str());
    else
      table.print(format);
    return 0;
  });
}

int query_eval(const std::string& db, const std::string& run, Format format) {
  return with_snapshot(db, [&](const MetricsStore& store) -> int {
    const auto runs =
        select_runs(store, run.empty() ? std::vector<std::string>{} : std::vector<std::string>{run});
    if (!runs) return report(runs.error());
    std::vector<metrics_store::EvaluationRecord> all;
    std::set<std::string> keys;
    for (const std::string& r : *runs) {
      const auto evaluations = store.evaluations(r);
      if (!evaluations) return report(evaluations.error());
      for (const auto& e : *evaluations) {
        for (const auto& [key, value] : e.metrics) keys.insert(key);
        all.push_back(e);
      }
    }
    if (format == Format::kJson) {
      Json out = Json::array();
      for (const auto& e : all) {
        Json metrics = Json::object();
        for (const auto& [key, value] : e.metrics) metrics[key] = json_number(value);
        out.push_back({{"run_id", e.run_id},
                       {"version", e.version},
                       {"samples", e.samples},
                       {"finished_unix_s", json_number(e.finished_unix_s)},
                       {"metrics", metrics}});
      }
      std::printf("%s\n", out.dump(2).c_str());
      return 0;
    }
    Table table;
    table.header = {"run_id", "version", "samples"};
    table.header.insert(table.header.end(), keys.begin(), keys.end());
    table.numeric = std::vector<bool>(table.header.size(), true);
    table.numeric[0] = false;
    for (const auto& e : all) {
      std::map<std::string, double> by_key(e.metrics.begin(), e.metrics.end());
      std::vector<std::string> row = {e.run_id, std::to_string(e.version), std::to_string(e.samples)};
      for (const std::string& key : keys) {
        const auto at = by_key.find(key);
        row.push_back(at == by_key.end() ? (format == Format::kCsv ? "" : "-") : number(at->second));
      }
      table.rows.push_back(std::move(row));
    }
    if (all.empty() && format == Format::kTable)
      std::fprintf(stderr, "%s: no evaluations yet\n", db.c_str());
    table.print(format);
    return 0;
  });
}

struct PlotArgs {
  std::string db, out, title;
  std::vector<std::string> metrics, runs;
  int width = 960, height = 540;
};

int plot(const PlotArgs& args) {
  return with_snapshot(args.db, [&](const MetricsStore& store) -> int {
    const auto runs = select_runs(store, args.runs);
    if (!runs) return report(runs.error());
    std::vector<metrics_store::PlotPanel> panels;
    std::set<std::string> runs_drawn;
    for (const std::string& metric : args.metrics) {
      metrics_store::PlotPanel panel{metric, {}};
      for (const std::string& run : *runs) {
        auto points = store.curve(metric, run);
        if (!points) return report(points.error());
        if (points->empty()) continue;
        runs_drawn.insert(run);
        panel.series.push_back({run, std::move(*points)});
      }
      if (panel.series.empty()) return report(no_values(store, metric, *runs));
      panels.push_back(std::move(panel));
    }
    const auto image = metrics_store::draw_plot(
        panels, {.width = args.width, .height = args.height, .title = args.title});
    if (!image) return report(image.error());
    if (auto s = metrics_store::write_png(args.out, *image); !s) return report(s.error());
    std::printf("%s: %dx%d, %zu metric(s), %zu run(s)\n", args.out.c_str(), args.width, args.height,
                panels.size(), runs_drawn.size());
    return 0;
  });
}

}  // namespace

void add_metrics_commands(CLI::App& app) {
  {
    auto* query = app.add_subcommand("query", "Print what the evaluator archived in a database");
    query->require_subcommand(1);
    query->fallthrough();  // --db, --csv and --json may also follow the subcommand
    struct Args {
      std::string db, metric, run;
      bool csv = false, json = false;
      Format format() const { return json ? Format::kJson : csv ? Format::kCsv : Format::kTable; }
    };
    auto args = std::make_shared<Args>();
    query->add_option("--db", args->db, "the metrics database (SQLite)")
        ->required()
        ->check(readable_file());
    auto* csv = query->add_flag("--csv", args->csv, "print CSV");
    query->add_flag("--json", args->json, "print JSON")->excludes(csv);

    auto* runs = query->add_subcommand("runs", "The runs: progress, row counts and parameters");
    on_run(runs, [args] { return query_runs(args->db, args->format()); });

    auto* curve = query->add_subcommand(
        "curve",
        "A metric over versions: iter.<key> (learner iterations: iter.loss, iter.samples, "
        "iter.dropped[.<reason>]), eval.<key> (evaluations: eval.penetration_rate), "
        "sample.<key> or <key> (mean over accepted samples: r_imit, r_anti, failed, "
        "sample.count, ...)");
    curve->add_option("METRIC", args->metric, "the metric's name")->required();
    curve->add_option("--run", args->run, "one run (default: every run)");
    on_run(curve, [args] {
      return query_curve(args->db, args->metric, args->run, args->format());
    });

    auto* eval = query->add_subcommand("eval", "The fixed-seed evaluations: metrics per version");
    eval->add_option("--run", args->run, "one run (default: every run)");
    on_run(eval, [args] {
      return query_eval(args->db, args->run, args->format());
    });
  }

  {
    auto* plot_cmd =
        app.add_subcommand("plot", "Draw metrics over versions into a PNG (one panel per metric)");
    auto args = std::make_shared<PlotArgs>();
    plot_cmd->add_option("--db", args->db, "the metrics database (SQLite)")
        ->required()
        ->check(readable_file());
    plot_cmd
        ->add_option("--metric", args->metrics,
                     "a metric, as for `dancerl query curve` (repeat for more panels)")
        ->required();
    plot_cmd->add_option("--run", args->runs, "a run to draw (repeatable; default: every run)");
    plot_cmd->add_option("--out", args->out, "the .png file to write")->required();
    plot_cmd->add_option("--width", args->width, "image width (pixels)")
        ->check(cli::range(200, 8000))
        ->capture_default_str();
    plot_cmd->add_option("--height", args->height, "image height (pixels)")
        ->check(cli::range(120, 8000))
        ->capture_default_str();
    plot_cmd->add_option("--title", args->title, "a title above the panels");
    on_run(plot_cmd, [args] { return plot(*args); });
  }
}

}  // namespace dancerl::cli
