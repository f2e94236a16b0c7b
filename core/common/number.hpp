#pragma once
// A double as text: the shortest form that reads back as the same double (std::to_chars),
// e.g. 1.25e-05, 0.3, 1e+308. For command lines passed on, stored settings and messages:
// std::to_string keeps 6 decimals (1.25e-5 becomes "0.000013", 4e-7 "0.000000").

#include <charconv>
#include <string>

namespace dancerl {

inline std::string shortest_number(double v) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, v).ptr;
  return std::string(text, end);
}

}  // namespace dancerl
