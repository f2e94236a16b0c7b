#include "storage/interchange/bvh_parse.hpp"

#include <cctype>
#include <charconv>
#include <cmath>

#include "core/common/binary_io.hpp"

namespace dancerl::interchange {
namespace {

struct Token {
  std::string_view text;
  int line = 0;
};

// Whitespace-separated tokens with their line numbers; handles \r\n.
std::vector<Token> tokenize(std::string_view text) {
  std::vector<Token> tokens;
  int line = 1;
  size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
      ++i;
    } else {
      const size_t begin = i;
      while (i < text.size() && !std::isspace(static_cast<unsigned char>(text[i]))) ++i;
      tokens.push_back({text.substr(begin, i - begin), line});
    }
  }
  return tokens;
}

std::optional<double> parse_number(std::string_view s) {
  double x = 0;
  const char* begin = s.data();
  if (!s.empty() && s.front() == '+') ++begin;  // from_chars rejects a leading '+'
  const auto [end, ec] = std::from_chars(begin, s.data() + s.size(), x);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

std::optional<Channel> parse_channel(std::string_view s) {
  if (s.size() != 9 || (s.substr(1) != "position" && s.substr(1) != "rotation"))
    return std::nullopt;
  Channel ch;
  ch.kind = s.substr(1) == "position" ? ChannelKind::kPosition : ChannelKind::kRotation;
  switch (s[0]) {
    case 'X':
    case 'x':
      ch.axis = Axis::kX;
      break;
    case 'Y':
    case 'y':
      ch.axis = Axis::kY;
      break;
    case 'Z':
    case 'z':
      ch.axis = Axis::kZ;
      break;
    default:
      return std::nullopt;
  }
  return ch;
}

// A token as shown in an error: at most 32 characters, non-printable bytes as '?', so a
// binary file gives a readable one-line message.
std::string shown(std::string_view token) {
  std::string s(token.substr(0, 32));
  for (char& c : s)
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  return token.size() > 32 ? s + "..." : s;
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& path) : tokens_(tokenize(text)), path_(path) {}

  Result<BvhClip> parse() {
    if (!expect_keyword("HIERARCHY")) return error();
    if (!at_end() && peek().text == "ROOT") clip_.root_line = peek().line;
    if (!expect_keyword("ROOT")) return error();
    if (!parse_joint(-1)) return error();
    if (!expect_keyword("MOTION")) return error();
    if (!parse_motion()) return error();
    return std::move(clip_);
  }

 private:
  bool at_end() const { return pos_ >= tokens_.size(); }
  const Token& peek() const { return tokens_[pos_]; }
  int line() const {
    if (tokens_.empty()) return 1;
    return at_end() ? tokens_.back().line : peek().line;
  }
  bool problem(int line, const std::string& what) {
    if (!error_) error_ = Error{path_ + ":" + std::to_string(line) + ": " + what};
    return false;
  }
  std::unexpected<Error> error() const { return std::unexpected(*error_); }

  bool expect_keyword(std::string_view keyword) {
    if (at_end())
      return problem(line(), "unexpected end of file, expected " + std::string(keyword));
    if (peek().text != keyword)
      return problem(peek().line,
                     "expected " + std::string(keyword) + ", found '" + shown(peek().text) + "'");
    ++pos_;
    return true;
  }

  bool read_vec3(Vec3& out, std::string_view what) {
    for (int c = 0; c < 3; ++c) {
      if (at_end()) return problem(line(), "unexpected end of file in " + std::string(what));
      const auto x = parse_number(peek().text);
      if (!x)
        return problem(peek().line, std::string(what) + " value '" + shown(peek().text) +
                                        "' is not a finite number");
      out[c] = *x;
      ++pos_;
    }
    return true;
  }

  bool parse_channels(BvhJoint& joint) {
    const int channels_line = peek().line;
    ++pos_;  // CHANNELS
    if (at_end()) return problem(channels_line, "CHANNELS without a count");
    const auto count = parse_number(peek().text);
    if (!count || *count != std::floor(*count) || *count < 0 || *count > 6)
      return problem(peek().line,
                     "CHANNELS count '" + shown(peek().text) + "' is not an integer in 0..6");
    ++pos_;
    bool seen[2][3] = {};
    for (int k = 0; k < static_cast<int>(*count); ++k) {
      const auto ch = at_end() ? std::nullopt : parse_channel(peek().text);
      if (!ch)
        return problem(channels_line,
                       "joint '" + joint.name + "' declares " +
                           std::to_string(static_cast<int>(*count)) + " channels but channel " +
                           std::to_string(k + 1) + " is missing or unknown ('" +
                           (at_end() ? std::string("end of file") : shown(peek().text)) +
                           "'; expected Xposition..Zrotation)");
      bool& dup = seen[ch->kind == ChannelKind::kRotation][static_cast<int>(ch->axis)];
      if (dup)
        return problem(channels_line,
                       "joint '" + joint.name + "' has channel " + channel_name(*ch) + " twice");
      dup = true;
      joint.channels.push_back(*ch);
      ++pos_;
    }
    return true;
  }

  // At the token after ROOT / JOINT: NAME { OFFSET x y z CHANNELS n ... children }
  bool parse_joint(int parent) {
    const int keyword_line = tokens_[pos_ - 1].line;
    if (at_end() || peek().text == "{") return problem(keyword_line, "joint without a name");
    BvhJoint joint;
    joint.name = std::string(peek().text);
    joint.parent = parent;
    joint.line = keyword_line;
    ++pos_;
    // Names with spaces are not BVH; a second word before '{' is an error.
    if (!expect_keyword("{")) return false;
    for (const BvhJoint& other : clip_.joints)
      if (other.name == joint.name)
        return problem(keyword_line, "joint name '" + joint.name + "' used twice (first on line " +
                                         std::to_string(other.line) + ")");
    bool has_offset = false, has_channels = false;
    const int self = static_cast<int>(clip_.joints.size());
    clip_.joints.push_back(joint);
    if (parent >= 0) clip_.joints[parent].children.push_back(self);
    while (true) {
      if (at_end())
        return problem(line(), "unexpected end of file inside joint '" + joint.name + "'");
      const Token t = peek();
      if (t.text == "}") {
        ++pos_;
        break;
      }
      if (t.text == "OFFSET") {
        ++pos_;
        if (has_offset) return problem(t.line, "joint '" + joint.name + "' has two OFFSETs");
        if (!read_vec3(clip_.joints[self].offset, "OFFSET")) return false;
        has_offset = true;
      } else if (t.text == "CHANNELS") {
        if (has_channels)
          return problem(t.line, "joint '" + joint.name + "' has two CHANNELS lines");
        if (!parse_channels(clip_.joints[self])) return false;
        has_channels = true;
      } else if (t.text == "JOINT") {
        if (!has_offset || !has_channels)
          return problem(t.line, "joint '" + joint.name + "' has no " +
                                     (has_offset ? "CHANNELS" : "OFFSET") + " before its children");
        ++pos_;
        if (!parse_joint(self)) return false;
      } else if (t.text == "End") {
        ++pos_;
        if (at_end() || peek().text != "Site") return problem(t.line, "expected 'End Site'");
        ++pos_;
        if (clip_.joints[self].end_site)
          return problem(t.line, "joint '" + joint.name + "' has two End Sites");
        if (!expect_keyword("{") || !expect_keyword("OFFSET")) return false;
        Vec3 end;
        if (!read_vec3(end, "End Site OFFSET")) return false;
        if (!at_end() && peek().text == "CHANNELS")
          return problem(peek().line, "an End Site has no channels");
        if (!expect_keyword("}")) return false;
        clip_.joints[self].end_site = end;
      } else {
        return problem(t.line, "unexpected '" + shown(t.text) + "' in joint '" + joint.name +
                                   "' (expected OFFSET, CHANNELS, JOINT, End Site or })");
      }
    }
    if (!has_offset) return problem(keyword_line, "joint '" + joint.name + "' has no OFFSET");
    if (!has_channels)
      return problem(keyword_line, "joint '" + joint.name + "' has no CHANNELS line");
    return true;
  }

  // MOTION was consumed. "Frames: N", "Frame Time: T", then N lines of values.
  bool parse_motion() {
    if (!expect_keyword("Frames:")) return false;
    if (at_end()) return problem(line(), "unexpected end of file after Frames:");
    const auto frames = parse_number(peek().text);
    if (!frames || *frames != std::floor(*frames) || *frames < 1 || *frames > 1e7)
      return problem(peek().line, "Frames: '" + shown(peek().text) + "' is not a positive integer");
    ++pos_;
    if (!expect_keyword("Frame") || !expect_keyword("Time:")) return false;
    if (at_end()) return problem(line(), "unexpected end of file after Frame Time:");
    const auto ft = parse_number(peek().text);
    if (!ft || !(*ft > 0) || *ft > 10)
      return problem(peek().line, "Frame Time: '" + shown(peek().text) +
                                      "' is not a positive number of seconds");
    ++pos_;
    clip_.frame_time_s = *ft;

    int columns = 0;
    for (BvhJoint& j : clip_.joints) {
      j.first_channel = columns;
      columns += static_cast<int>(j.channels.size());
    }
    clip_.channel_count = columns;
    const int n = static_cast<int>(*frames);
    clip_.values.resize(n, columns);
    for (int f = 0; f < n; ++f) {
      if (at_end())
        return problem(line(), "the file ends after " + std::to_string(f) + " of " +
                                   std::to_string(n) + " frames (Frames: says " +
                                   std::to_string(n) + ")");
      // One frame is one line; blank lines before a frame are skipped.
      const int frame_line = peek().line;
      if (f == 0) clip_.first_frame_line = frame_line;
      int k = 0;
      while (!at_end() && peek().line == frame_line) {
        if (k < columns) {
          const auto x = parse_number(peek().text);
          if (!x)
            return problem(frame_line, "frame " + std::to_string(f) + ": value " +
                                           std::to_string(k + 1) + " '" + shown(peek().text) +
                                           "' is not a finite number");
          clip_.values(f, k) = *x;
        }
        ++k;
        ++pos_;
      }
      if (k != columns)
        return problem(frame_line, "frame " + std::to_string(f) + " has " + std::to_string(k) +
                                       " values, the hierarchy declares " +
                                       std::to_string(columns) + " channels");
    }
    if (!at_end())
      return problem(peek().line, "more frame lines than Frames: " + std::to_string(n));
    return true;
  }

  std::vector<Token> tokens_;
  size_t pos_ = 0;
  std::string path_;
  BvhClip clip_;
  std::optional<Error> error_;
};

}  // namespace

std::string channel_name(const Channel& channel) {
  return std::string(1, axis_letter(channel.axis)) +
         (channel.kind == ChannelKind::kPosition ? "position" : "rotation");
}

Result<BvhClip> parse_bvh(std::string_view text, const std::string& path) {
  return Parser(text, path).parse();
}

Result<BvhClip> read_bvh(const std::string& path) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return std::unexpected(bytes.error());
  const std::string_view text(reinterpret_cast<const char*>(bytes->data()), bytes->size());
  return parse_bvh(text, path);
}

}  // namespace dancerl::interchange
