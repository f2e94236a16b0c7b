#pragma once
// The corpus's music styles. A style decides the tempo range, drum pattern, bass line and
// timbres of a track (music_synth.cpp) and which moves its dancers prefer (choreography.cpp).

#include <array>
#include <optional>
#include <string_view>

namespace dancerl::corpus {

enum class Style : int { kHouse = 0, kHipHop, kFunk, kBreakbeat, kLatin };

inline constexpr int kNumStyles = 5;
inline constexpr std::array<Style, kNumStyles> kStyles = {
    Style::kHouse, Style::kHipHop, Style::kFunk, Style::kBreakbeat, Style::kLatin};

inline constexpr std::string_view style_name(Style style) {
  constexpr std::array<std::string_view, kNumStyles> names = {"house", "hiphop", "funk",
                                                              "breakbeat", "latin"};
  return names[static_cast<int>(style)];
}

inline std::optional<Style> parse_style(std::string_view name) {
  for (const Style s : kStyles)
    if (style_name(s) == name) return s;
  return std::nullopt;
}

struct TempoRange {
  double min_bpm;
  double max_bpm;
};

// house 120-128 (four-on-the-floor), hip-hop 85-95 (boom-bap), funk/pop 100-115,
// breakbeat 130-140, latin/reggaeton 90-100 (dembow).
inline constexpr TempoRange tempo_range(Style style) {
  constexpr std::array<TempoRange, kNumStyles> ranges = {TempoRange{120, 128}, TempoRange{85, 95},
                                                         TempoRange{100, 115}, TempoRange{130, 140},
                                                         TempoRange{90, 100}};
  return ranges[static_cast<int>(style)];
}

}  // namespace dancerl::corpus
