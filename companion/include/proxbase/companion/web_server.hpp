// The companion's web server: HTTPS (or plain HTTP, on loopback only, for tests) serving the
// app's static files, and WebSocket connections carrying the app's JSON messages. Boost.Beast on
// Boost.Asio (Debian's libboost-dev): a well-kept HTTP/WebSocket implementation on the same I/O
// library and OpenSSL binding the rest of the system can use, header-only, no second event loop
// or HTTP parser of our own.
//
// One I/O thread. Every handler runs on it and must not block: the companion's Stop is received,
// published and acked on this thread, and on_tick (every tick) is where the companion proves the
// thread alive (the Stop writer's liveliness, systemd's watchdog). Anything slow is the caller's
// to hand to another thread.
//
// Bounded whatever a client does (companion/README.md, "What a client cannot do"):
//   - connections: at most max_per_address per address and max_connections in all, and
//     max_new_connections_per_second from one address (the excess closed at once). A new
//     connection from an address with none is always taken: when the total is reached (or the
//     process is out of file descriptors) a connection is closed for it, the oldest one not yet
//     a WebSocket of the address holding the most such (a WebSocket only when no other kind is
//     open), so the robot's own Stop page always gets its first connection;
//   - accept errors (EMFILE, ENFILE, ECONNABORTED, ...) are counted, backed off and retried:
//     the accept loop never ends but with stop();
//   - a slow reader: a client whose queued output exceeds max_outbox_bytes, or whose oldest
//     queued message waited write_stall, is dropped;
//   - messages of more than max_message_bytes close the connection (1009); binary frames are
//     passed on marked as such, for the caller to refuse; a connection is read at most
//     max_messages_per_second (flow control: a flood waits in its own socket);
//   - HTTP: the request (head and body) within request_timeout of the connection, 8 KiB of
//     head, no body; Host and Origin checked (http_policy.hpp) before anything is served or
//     upgraded;
//   - TLS: 1.2 with AEAD suites (ECDHE, AES-GCM, ChaCha20-Poly1305) or 1.3.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace proxbase::companion {

class WebServerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct WebLimits {
  std::size_t max_connections = 256;               // in all (below LimitNOFILE in the unit)
  std::size_t max_per_address = 16;                // per remote address
  std::size_t max_new_connections_per_second = 20; // per remote address (a burst of as many)
  std::size_t max_message_bytes = 16 * 1024;       // one WebSocket message
  std::size_t max_messages_per_second = 100;       // read from one connection (a burst of as many)
  std::size_t max_outbox_bytes = 512 * 1024;       // queued output per client
  std::size_t socket_send_buffer = 64 * 1024;      // SO_SNDBUF per connection (the kernel's part)
  std::chrono::milliseconds write_stall{5000};     // oldest queued output waiting this long: dropped
  std::chrono::milliseconds request_timeout{10000};  // TCP + TLS handshake + HTTP request
  std::chrono::milliseconds accept_backoff_max{1000};
};

struct WebServerOptions {
  std::string address = "0.0.0.0";  // plain HTTP only with a loopback address
  unsigned short port = 8443;        // 0 = any free port (tests)
  bool tls = true;
  std::string cert_file, key_file;   // PEM, for tls
  std::filesystem::path web_root;    // the app's files; "/" is index.html
  // The robot's own names for Host/Origin beside those on the certificate (tls) or the listen
  // address and loopback names (plain).
  std::vector<std::string> extra_hosts;
  WebLimits limits;
  std::chrono::milliseconds tick{50};  // on_tick period
};

using ClientId = std::uint64_t;

struct ClientInfo {
  std::string address;  // the remote IP address
};

struct WebHandlers {
  std::function<void(ClientId, const ClientInfo&)> on_open;
  std::function<void(ClientId, std::string_view text, bool binary)> on_message;
  std::function<void(ClientId)> on_close;
  std::function<void()> on_tick;  // every options.tick, on the I/O thread
};

struct WebServerStats {
  std::uint64_t accepted = 0, accept_errors = 0, evicted = 0, refused_per_address = 0;
  std::uint64_t refused_host = 0, refused_origin = 0, dropped_slow = 0, too_big = 0, paced = 0;
  std::size_t open_connections = 0, websockets = 0;
};

class WebServer {
 public:
  // Throws WebServerError: plain HTTP on a non-loopback address, unreadable certificate or key,
  // a web root without index.html, the port in use.
  WebServer(WebServerOptions options, WebHandlers handlers);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  unsigned short port() const noexcept;
  // Thread-safe: queued to the I/O thread; a closed client is skipped.
  void send(ClientId client, std::string text);
  void broadcast(std::string text);
  void close(ClientId client);
  // Runs fn on the I/O thread (fn must not block).
  void post(std::function<void()> fn);
  // The names Host and Origin may carry (lower case).
  const std::vector<std::string>& hosts() const noexcept;
  WebServerStats stats() const;  // thread-safe snapshot
  void stop();

  class Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback_address(const std::string& address);

}  // namespace proxbase::companion
