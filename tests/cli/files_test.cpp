// Every command that reads a file, given a directory, a FIFO, an empty file and a truncated
// file of the right kind: one line `dancerl: error: ...` naming the file, a non-zero exit,
// and no hang (a FIFO is refused before it is opened). Every command that writes a file, on
// a tmpfs that is full (root only): a non-zero exit naming the file and the reason, and no
// file, partial or temporary, left behind.

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "tests/support/run_command.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::run_dancerl;
using testing::run_dancerl_split;

class CliFiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dancerl_cli_files_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const fs::path corpus = dir_ / "corpus";
    auto r = run_dancerl("corpus make --out " + corpus.string() + " --tracks 5 --dancers 1");
    if (r.exit_code != 0) return setup_error(r.output);
    r = run_dancerl("pretrain --corpus " + corpus.string() + " --out " +
                    (dir_ / "tiny.ckpt").string() +
                    " --preset tiny --steps 2 --warmup 1 --validation-windows 0 --threads 1");
    if (r.exit_code != 0) return setup_error(r.output);
    for (const auto& e : fs::recursive_directory_iterator(corpus)) {
      if (e.path().extension() == ".motion" && motion_.empty()) motion_ = e.path();
      if (e.path().extension() == ".wav" && wav_.empty()) wav_ = e.path();
    }
    r = run_dancerl("export " + motion_.string() + " --out " + (dir_ / "clip.bvh").string());
    if (r.exit_code != 0) return setup_error(r.output);
    sqlite3* db = nullptr;
    sqlite3_open((dir_ / "m.db").c_str(), &db);
    sqlite3_exec(db, "CREATE TABLE t (x); INSERT INTO t VALUES (zeroblob(20000));", nullptr,
                 nullptr, nullptr);
    sqlite3_close(db);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static void setup_error(const std::string& e) { error_ = e; }
  void SetUp() override { ASSERT_TRUE(error_.empty()) << error_; }

  // The bad inputs: a folder, a FIFO, an empty file, and `good` cut to half its size.
  static std::vector<fs::path> bad_inputs(const std::string& tag, const fs::path& good) {
    const fs::path folder = dir_ / (tag + ".dir"), fifo = dir_ / (tag + ".fifo"),
                   empty = dir_ / (tag + ".empty");
    const fs::path truncated = dir_ / (tag + ".truncated" + good.extension().string());
    fs::create_directories(folder);
    if (!fs::exists(fifo)) mkfifo(fifo.c_str(), 0644);
    std::ofstream(empty).close();
    fs::copy_file(good, truncated, fs::copy_options::overwrite_existing);
    fs::resize_file(truncated, fs::file_size(good) / 2);
    return {folder, fifo, empty, truncated};
  }

  static fs::path dir_, motion_, wav_;
  static std::string error_;
};
fs::path CliFiles::dir_, CliFiles::motion_, CliFiles::wav_;
std::string CliFiles::error_;

struct Reader {
  std::string tag;      // names the bad files
  std::string command;  // with @ where the file goes
  std::string good;     // a good file of the kind ("" : a made-up one)
};

TEST_F(CliFiles, EveryReaderRefusesABadFileInOneLine) {
  const std::string out = (dir_ / "out").string();
  const fs::path npz = dir_ / "poses.npz";
  {
    std::ofstream f(npz, std::ios::binary);
    f << "PK\x03\x04" << std::string(200, 'x');
  }
  const std::vector<Reader> readers = {
      {"motion", "motion info @", motion_.string()},
      {"npz", "motion import @ --out " + out + ".motion", npz.string()},
      {"wav", "music features @", wav_.string()},
      {"wav", "music beats @", wav_.string()},
      {"motion", "render @ --out " + out + ".mp4", motion_.string()},
      {"wav", "render " + motion_.string() + " --out " + out + ".mp4 --music @", wav_.string()},
      {"motion", "score @", motion_.string()},
      {"motion", "physics imitate @", motion_.string()},
      {"motion", "export @ --out " + out + ".bvh", motion_.string()},
      {"bvh", "import @ --out " + out + ".motion", (dir_ / "clip.bvh").string()},
      {"ckpt", "model info @", (dir_ / "tiny.ckpt").string()},
      {"ckpt", "generate --ckpt @ --music " + wav_.string() + " --out " + out + ".motion",
       (dir_ / "tiny.ckpt").string()},
      {"wav",
       "generate --ckpt " + (dir_ / "tiny.ckpt").string() + " --music @ --out " + out + ".motion",
       wav_.string()},
      {"db", "query --db @ runs", (dir_ / "m.db").string()},
  };
  for (const Reader& r : readers)
    for (const fs::path& bad : bad_inputs(r.tag, r.good)) {
      std::string args = r.command;
      args.replace(args.find('@'), 1, bad.string());
      const auto result = testing::run_shell("timeout 20 '" + testing::dancerl_exe() + "' " + args +
                                             " 2>'" + (dir_ / "err.txt").string() + "' >/dev/null");
      const std::string err = testing::read_text(dir_ / "err.txt");
      SCOPED_TRACE(args + "\n" + err);
      EXPECT_NE(result.exit_code, 0);
      EXPECT_NE(result.exit_code, 124) << "it hung";
      EXPECT_EQ(err.rfind("dancerl: error: ", 0), 0u);
      EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one line";
      EXPECT_NE(err.find(bad.string()), std::string::npos) << "the file is named";
    }
  // A corpus folder that is not one.
  for (const fs::path& bad : bad_inputs("corpus", motion_)) {
    if (fs::is_directory(bad)) continue;  // an empty folder is an empty corpus: its own message
    const auto result = run_dancerl_split("corpus info " + bad.string(), dir_);
    EXPECT_NE(result.exit_code, 0) << bad;
    EXPECT_NE(result.err.find(bad.string() + ": not a directory"), std::string::npos) << result.err;
  }
  // CLI11's own errors are in the same form.
  const auto missing = run_dancerl_split("motion info", dir_);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_EQ(missing.err, "dancerl: error: FILE is required (dancerl --help)\n");
}

// The writers on a tmpfs left with no free byte (needs root to mount one).
TEST_F(CliFiles, EveryWriterOnAFullDiskFailsNamingTheFileAndLeavesNothing) {
  if (geteuid() != 0) GTEST_SKIP() << "mounting a tmpfs needs root";
  const fs::path mnt = dir_ / "full";
  fs::create_directories(mnt);
  if (mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=256k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs: " << std::strerror(errno);
  struct Unmount {
    fs::path at;
    ~Unmount() { umount2(at.c_str(), MNT_DETACH); }
  } unmount{mnt};
  {
    std::ofstream filler(mnt / "filler", std::ios::binary);
    const std::string block(1024, 'x');
    while (filler.write(block.data(), static_cast<std::streamsize>(block.size()))) filler.flush();
  }
  const std::vector<std::pair<std::string, fs::path>> writers = {
      {"render " + motion_.string() + " --seconds 1 --width 64 --height 48 --out @",
       mnt / "clip.mp4"},
      {"render " + motion_.string() + " --frame 3 --width 64 --height 48 --out @",
       mnt / "still.png"},
      {"export " + motion_.string() + " --out @", mnt / "clip.bvh"},
      {"export " + motion_.string() + " --out @", mnt / "clip.glb"},
      {"physics mjcf --out @", mnt / "humanoid.xml"},
      {"generate --ckpt " + (dir_ / "tiny.ckpt").string() + " --music " + wav_.string() +
           " --seconds 5 --out @",
       mnt / "dance.motion"},
      {"corpus make --tracks 1 --dancers 1 --out @", mnt / "corpus"},
  };
  for (const auto& [command, out] : writers) {
    std::string args = command;
    args.replace(args.find('@'), 1, out.string());
    const auto result = testing::run_shell("timeout 120 '" + testing::dancerl_exe() + "' " + args +
                                           " 2>'" + (dir_ / "err.txt").string() + "' >/dev/null");
    const std::string err = testing::read_text(dir_ / "err.txt");
    SCOPED_TRACE(args + "\n" + err);
    EXPECT_NE(result.exit_code, 0);
    EXPECT_EQ(err.rfind("dancerl: error: ", 0), 0u);
    EXPECT_NE(err.find(out.string()), std::string::npos) << "the file is named";
    EXPECT_NE(err.find("No space left on device"), std::string::npos) << "the reason is given";
    std::vector<std::string> left;
    for (const auto& e : fs::recursive_directory_iterator(mnt))
      if (e.is_regular_file() && e.path().filename() != "filler") left.push_back(e.path().string());
    EXPECT_TRUE(left.empty()) << left.front();
    fs::remove_all(mnt / "corpus");
  }
}

}  // namespace
}  // namespace dancerl
