#pragma once
// Fast DDS's shared-memory transport leaves its files in /dev/shm when a process dies
// without closing them (kill -9, a crash, a power cut): a segment `fastrtps_<16 hex>` with
// its lock file `fastrtps_<16 hex>_el`, and a port `fastrtps_port<N>` with its lock files
// `fastrtps_port<N>_el` / `_sl` and its mutex `sem.fastrtps_port<N>_mutex`. A live owner
// keeps an flock on the lock file, so a lock file we can lock exclusively belongs to a
// dead process: its files go. This is what `fastdds shm clean` does (the Python tool of
// fastdds-tools, /usr/share/fastdds/shm/clean.py), in C++ so that every role runs it when
// it creates its participant and a host never fills its /dev/shm with dead segments.

#include <filesystem>
#include <string>
#include <vector>

namespace dancerl::bus {

struct ShmCleanReport {
  int segments_removed = 0;          // dead segments (each: the segment and its _el file)
  int ports_removed = 0;             // dead ports (each: the port, its lock files, its mutex)
  int in_use = 0;                    // lock files held by a live process (left alone)
  std::vector<std::string> removed;  // the file names removed
};

// Removes the files of dead Fast DDS shared-memory segments and ports under `dir`.
// Never touches a file whose lock is held, nor any file that is not Fast DDS's, nor a lock
// file younger than `min_age_s` (a process that is creating it right now has not locked it
// yet).
ShmCleanReport clean_stale_shared_memory(const std::filesystem::path& dir = "/dev/shm",
                                         double min_age_s = 5.0);

// The above on /dev/shm, once per process; logs one line to stderr when it removed
// something. Participant::create calls it.
void clean_stale_shared_memory_once();

}  // namespace dancerl::bus
