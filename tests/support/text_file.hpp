#pragma once
// The whole text of a file ("" when it cannot be read): logs and configs a test inspects.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace dancerl::testing {

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace dancerl::testing
