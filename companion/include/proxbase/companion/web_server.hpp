// The companion's web server: HTTPS (or plain HTTP, on loopback only, for tests) serving the
// app's static files, and WebSocket connections carrying the app's JSON messages. Boost.Beast on
// Boost.Asio (Debian's libboost-dev): a well-kept HTTP/WebSocket implementation on the same I/O
// library and OpenSSL binding the rest of the system can use, header-only, no second event loop
// or HTTP parser of our own. One I/O thread; handlers run on it and must not block.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

namespace proxbase::companion {

class WebServerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct WebServerOptions {
  std::string address = "0.0.0.0";  // plain HTTP only with a loopback address
  unsigned short port = 8443;        // 0 = any free port (tests)
  bool tls = true;
  std::string cert_file, key_file;   // PEM, for tls
  std::filesystem::path web_root;    // the app's files; "/" is index.html
};

using ClientId = std::uint64_t;

struct WebHandlers {
  std::function<void(ClientId)> on_open;
  std::function<void(ClientId, const std::string& text)> on_message;
  std::function<void(ClientId)> on_close;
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
  void stop();

  class Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback_address(const std::string& address);

}  // namespace proxbase::companion
