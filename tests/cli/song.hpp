#pragma once
// A short song for the command tests: the first seconds of the default corpus's first
// track (synthesized, so no file is needed), as WAV and, encoded by ffmpeg, MP3 and OGG.

#include <string>

namespace dancerl::cli::testing {

struct Song {
  std::string wav, mp3, ogg;
  double seconds = 0;
};

// Writes DIR/song.wav (22050 Hz mono 16-bit), DIR/song.mp3 (libmp3lame 192 kb/s) and
// DIR/song.ogg (libvorbis q5). Empty mp3/ogg paths when ffmpeg failed.
Song make_song(const std::string& dir, double seconds);

bool have(const std::string& program);  // on PATH

// A shell command's stdout and stderr together, and its exit code.
struct Output {
  int exit_code = -1;
  std::string text;
};
Output shell(const std::string& command);

}  // namespace dancerl::cli::testing
