#pragma once
// Line charts as inline SVG, drawn here so the page needs no plotting library and nothing
// from the network: one polyline over (x, y) points (a NaN y breaks the line), a dot per
// point, the axes' end values as labels, and a title.

#include <string>
#include <utility>
#include <vector>

namespace dancerl::dashboard {

struct ChartStyle {
  int width = 380, height = 220;  // px
  std::string colour = "#1f77b4";
};

// <svg class="chart" data-metric="METRIC" ...>...</svg>. Titles and labels are escaped.
std::string line_chart(const std::string& metric, const std::string& title,
                       const std::vector<std::pair<double, double>>& points,
                       const ChartStyle& style = {});

// "&", "<", ">", '"' and "'" as entities: text and attribute values from the database.
std::string escape_html(const std::string& text);

// A number for a label: 4 significant digits, "-" for NaN.
std::string short_number(double value);

}  // namespace dancerl::dashboard
