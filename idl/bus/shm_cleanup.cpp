#include "idl/bus/shm_cleanup.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <regex>
#include <system_error>

namespace dancerl::bus {

namespace {

// True when nobody holds a lock on `path`: we could take it exclusively. The lock is
// released again when the descriptor closes (after the files are gone).
struct LockProbe {
  int fd = -1;
  bool free = false;
  explicit LockProbe(const std::filesystem::path& path) {
    fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) return;  // gone already, or not ours to open: leave it
    free = ::flock(fd, LOCK_EX | LOCK_NB) == 0;
  }
  ~LockProbe() {
    if (fd >= 0) ::close(fd);
  }
  LockProbe(const LockProbe&) = delete;
  LockProbe& operator=(const LockProbe&) = delete;
};

bool remove_file(const std::filesystem::path& path, ShmCleanReport& report) {
  std::error_code ec;
  if (!std::filesystem::remove(path, ec) || ec) return false;
  report.removed.push_back(path.filename().string());
  return true;
}

}  // namespace

ShmCleanReport clean_stale_shared_memory(const std::filesystem::path& dir, double min_age_s) {
  ShmCleanReport report;
  // The names Fast DDS 2.9 gives them (rtps/transport/shared_mem/SharedMemGlobal.hpp).
  static const std::regex segment_lock(R"(fastrtps_[0-9a-f]{16}_el)");
  static const std::regex port_lock(R"((fastrtps_port[0-9]{1,5})_(el|sl))");
  std::vector<std::filesystem::path> locks;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (std::regex_match(name, segment_lock) || std::regex_match(name, port_lock))
      locks.push_back(it->path());
  }
  const auto now = std::filesystem::file_time_type::clock::now();
  for (const std::filesystem::path& lock : locks) {
    const std::string name = lock.filename().string();
    const auto written = std::filesystem::last_write_time(lock, ec);
    if (ec || std::chrono::duration<double>(now - written).count() < min_age_s) continue;
    LockProbe probe(lock);
    if (probe.fd < 0) continue;
    if (!probe.free) {
      ++report.in_use;
      continue;
    }
    std::smatch port;
    if (std::regex_match(name, port, port_lock)) {
      // A port has both an _el and an _sl lock while in use; the port is dead only when
      // neither is held.
      const std::string stem = port[1].str();
      const std::filesystem::path other = dir / (stem + (port[2].str() == "el" ? "_sl" : "_el"));
      if (std::filesystem::exists(other)) {
        LockProbe other_probe(other);
        if (other_probe.fd >= 0 && !other_probe.free) {
          ++report.in_use;
          continue;
        }
        remove_file(other, report);
      }
      remove_file(dir / stem, report);
      remove_file(dir / ("sem." + stem + "_mutex"), report);
      remove_file(lock, report);
      ++report.ports_removed;
    } else {
      remove_file(dir / name.substr(0, name.size() - 3), report);  // the segment itself
      remove_file(lock, report);
      ++report.segments_removed;
    }
  }
  return report;
}

void clean_stale_shared_memory_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    const ShmCleanReport r = clean_stale_shared_memory();
    if (r.segments_removed + r.ports_removed > 0)
      std::fprintf(
          stderr,
          "dancerl: removed %d shared-memory segments and %d ports left in /dev/shm by dead "
          "Fast DDS processes\n",
          r.segments_removed, r.ports_removed);
  });
}

}  // namespace dancerl::bus
