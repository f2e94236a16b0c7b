#include "tests/cli/song.hpp"

#include "core/music/audio.hpp"
#include "synthesis/corpus.hpp"
#include "synthesis/music_synth.hpp"
#include "tests/support/run_command.hpp"

namespace dancerl::cli::testing {

Output shell(const std::string& command) {
  const auto r = dancerl::testing::run_shell(command + " 2>&1");
  return {r.exit_code, r.output};
}

bool have(const std::string& program) {
  return shell("command -v " + program + " > /dev/null").exit_code == 0;
}

Song make_song(const std::string& dir, double seconds) {
  const corpus::CorpusConfig config;
  const auto spec = corpus::make_track_spec(config.seed, 0, corpus::kStyles[0]);
  auto samples = corpus::synthesize_track(spec, config.sample_rate);
  samples.resize(static_cast<size_t>(seconds * config.sample_rate));
  Song song;
  song.seconds = seconds;
  song.wav = dir + "/song.wav";
  if (!music::write_wav(song.wav, samples, config.sample_rate)) return song;
  const std::string in = "ffmpeg -y -loglevel error -i '" + song.wav + "' ";
  if (shell(in + "-c:a libmp3lame -b:a 192k '" + dir + "/song.mp3'").exit_code == 0)
    song.mp3 = dir + "/song.mp3";
  if (shell(in + "-c:a libvorbis -q:a 5 '" + dir + "/song.ogg'").exit_code == 0)
    song.ogg = dir + "/song.ogg";
  return song;
}

}  // namespace dancerl::cli::testing
