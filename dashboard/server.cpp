#include "dashboard/server.hpp"

#include <httplib.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>

#include "dashboard/page.hpp"
#include "dashboard/svg.hpp"
#include "monitor/listener.hpp"
#include "storage/metrics_store/store.hpp"

namespace dancerl::dashboard {
namespace {

// Nothing the page loads comes from elsewhere: no CDN, no external font or script.
constexpr const char* kPolicy =
    "default-src 'none'; style-src 'unsafe-inline'; script-src 'unsafe-inline'; "
    "connect-src 'self'; img-src data:";

double now_unix_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Why binding host:port fails, from the system (httplib's bind_to_port only says false).
std::string bind_error(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found); rc)
    return std::string("unknown host (") + gai_strerror(rc) + ")";
  std::string why = "cannot bind";
  const int fd = socket(found->ai_family, found->ai_socktype, found->ai_protocol);
  if (fd >= 0) {
    const int yes = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    if (bind(fd, found->ai_addr, found->ai_addrlen) != 0) why = std::strerror(errno);
    close(fd);
  }
  freeaddrinfo(found);
  return why;
}

void send_html(httplib::Response& res, int status, const std::string& html) {
  res.status = status;
  res.set_header("Content-Security-Policy", kPolicy);
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_content(html, "text/html; charset=utf-8");
}

std::string error_page(int status, const std::string& message) {
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><link rel=\"icon\" "
         "href=\"data:,\"><title>dancerl: " +
         std::to_string(status) + "</title></head><body><p>" + escape_html(message) +
         "</p><p><a href=\"/\">the dashboard</a></p></body></html>\n";
}

}  // namespace

struct Server::Impl {
  ServerOptions options;
  httplib::Server http;
  int port = 0;
  std::mutex live_mutex;  // guards tracker (the poll thread writes, requests read)
  std::unique_ptr<monitor::Listener> listener;
  std::unique_ptr<monitor::Tracker> tracker;
  double listen_started_s = 0;

  std::optional<LiveView> live() {
    if (!tracker) return std::nullopt;
    std::lock_guard lock(live_mutex);
    const double now = now_unix_s();
    return LiveView{*options.domain, now - listen_started_s, tracker->snapshot(now)};
  }

  // The page or its content for the request's ?run=.
  void serve(const httplib::Request& req, httplib::Response& res, bool content_only) {
    const std::string run = req.has_param("run") ? req.get_param_value("run") : "";
    const auto data = read_dashboard(options.db, run);
    if (!data) {
      const bool unknown_run =
          !run.empty() && data.error().message.find("no run '") != std::string::npos;
      send_html(res, unknown_run ? 404 : 500,
                error_page(unknown_run ? 404 : 500, data.error().message));
      return;
    }
    PageOptions page{.served = true, .refresh_s = options.refresh_s, .live = live()};
    send_html(res, 200, content_only ? render_content(*data, page) : render_page(*data, page));
  }
};

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Server::~Server() = default;

int Server::port() const {
  return impl_->port;
}

Result<std::unique_ptr<Server>> Server::create(const ServerOptions& options) {
  if (options.port < 0 || options.port > 65535) return fail("--port must be in 0..65535");
  if (options.refresh_s < 1) return fail("--refresh must be at least 1 s");
  // The database must be one of ours before anything listens.
  if (auto store = metrics_store::MetricsStore::open(options.db, {.read_only = true}); !store)
    return std::unexpected(store.error());
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  Impl* self = impl.get();
  impl->http.Get("/", [self](const httplib::Request& req, httplib::Response& res) {
    self->serve(req, res, false);
  });
  impl->http.Get("/content", [self](const httplib::Request& req, httplib::Response& res) {
    self->serve(req, res, true);
  });
  impl->http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (res.body.empty())
      send_html(res, res.status, error_page(res.status, "nothing here: " + req.path));
  });
  // httplib's default sets SO_REUSEPORT, with which a second dashboard would share the port
  // (the kernel spreading requests over both); SO_REUSEADDR alone only allows a restart
  // while old connections linger in TIME_WAIT.
  impl->http.set_socket_options([](socket_t sock) {
    const int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  const std::string where = options.host + ":" + std::to_string(options.port);
  if (options.port == 0) {
    impl->port = impl->http.bind_to_any_port(options.host);
    if (impl->port < 0) return fail(where + ": cannot listen: " + bind_error(options.host, 0));
  } else {
    if (!impl->http.bind_to_port(options.host, options.port))
      return fail(where + ": cannot listen: " + bind_error(options.host, options.port));
    impl->port = options.port;
  }
  if (options.domain) {
    auto listener =
        monitor::Listener::create({.domain = *options.domain, .heartbeat = false}, now_unix_s());
    if (!listener) return std::unexpected(listener.error());
    impl->listener = std::move(*listener);
    impl->listen_started_s = now_unix_s();
    impl->tracker =
        std::make_unique<monitor::Tracker>(monitor::MonitorConfig{}, impl->listen_started_s);
  }
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

Status Server::run(std::atomic<bool>& stop) {
  Impl& impl = *impl_;
  std::thread watcher([&] {
    while (!stop.load()) {
      if (impl.listener) {
        std::lock_guard lock(impl.live_mutex);
        impl.listener->poll(*impl.tracker, now_unix_s());
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    impl.http.stop();
  });
  const bool ok = impl.http.listen_after_bind();
  const bool asked = stop.exchange(true);  // the server ending by itself stops the watcher too
  watcher.join();
  if (!ok && !asked) return fail("dashboard: the HTTP server stopped");
  return {};
}

}  // namespace dancerl::dashboard
