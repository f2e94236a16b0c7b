#pragma once
// `dancerl dashboard`: the page of dashboard/page.hpp over HTTP (cpp-httplib), read-only.
//   GET /            the page (?run=ID picks a run; default the newest)
//   GET /content     the page's content, what its script fetches every few seconds
// Everything else is 404. The database is opened read-only for every request (a fresh
// SQLite connection each time: requests run on httplib's threads, and a connection is used
// by one thread), so a running evaluator is never blocked and the file is never written.
// With a DDS domain, a monitor listener (monitor/listener.hpp, no heartbeat of its own:
// the dashboard only listens) runs in the background for the live participants.

#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "core/common/error.hpp"

namespace dancerl::dashboard {

struct ServerOptions {
  std::string db;
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port
  std::optional<int> domain;
  int refresh_s = 5;
};

class Server {
 public:
  // Checks the database (a dancerl metrics file), binds the port and starts the listener;
  // errors are one line ("127.0.0.1:8080: cannot listen: Address already in use").
  static Result<std::unique_ptr<Server>> create(const ServerOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;  // the bound port (the chosen one for port 0)
  // Serves until `stop` becomes true (a signal handler sets it); sets it when the server
  // ends by itself.
  Status run(std::atomic<bool>& stop);

 private:
  struct Impl;
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace dancerl::dashboard
