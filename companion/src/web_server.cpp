#include "proxbase/companion/web_server.hpp"

#include <utility>  // Boost 1.74's asio/awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

namespace proxbase::companion {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

bool is_loopback_address(const std::string& a) {
  if (a == "localhost" || a == "::1") return true;
  boost::system::error_code ec;
  const auto ip = asio::ip::make_address(a, ec);
  return !ec && ip.is_loopback();
}

namespace {

// Small enough for any of the app's messages; a larger one closes the connection.
constexpr std::size_t kMaxMessageBytes = 64 * 1024;

const char* content_type(const std::filesystem::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".js") return "text/javascript; charset=utf-8";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".png") return "image/png";
  if (e == ".json") return "application/json";
  if (e == ".webmanifest") return "application/manifest+json";
  return "application/octet-stream";
}

// The file under root for a request target, or empty (not found, or outside the root).
std::filesystem::path resolve(const std::filesystem::path& root, std::string target) {
  if (const auto q = target.find_first_of("?#"); q != std::string::npos) target.resize(q);
  if (target.empty() || target[0] != '/' || target.find("..") != std::string::npos ||
      target.find('\\') != std::string::npos) {
    return {};
  }
  if (target == "/") target = "/index.html";
  std::error_code ec;
  const auto p = std::filesystem::weakly_canonical(root / target.substr(1), ec);
  if (ec || p.string().rfind(root.string(), 0) != 0 || !std::filesystem::is_regular_file(p, ec)) {
    return {};
  }
  return p;
}

}  // namespace

class WebServer::Impl : public std::enable_shared_from_this<WebServer::Impl> {
 public:
  struct Client {
    std::function<void(std::string)> send;
    std::function<void()> close;
  };

  Impl(WebServerOptions o, WebHandlers h)
      : options_(std::move(o)), handlers_(std::move(h)), ssl_(asio::ssl::context::tls_server),
        acceptor_(io_) {
    if (!options_.tls && !is_loopback_address(options_.address)) {
      throw WebServerError("plain HTTP is refused on " + options_.address +
                           ": without TLS only a loopback address (tests) is allowed");
    }
    std::error_code fec;
    options_.web_root = std::filesystem::canonical(options_.web_root, fec);
    if (fec || !std::filesystem::is_regular_file(options_.web_root / "index.html")) {
      throw WebServerError("web root " + options_.web_root.string() + ": no index.html");
    }
    if (options_.tls) {
      boost::system::error_code ec;
      ssl_.set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                       asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                       asio::ssl::context::no_tlsv1_1);
      ssl_.use_certificate_chain_file(options_.cert_file, ec);
      if (ec) throw WebServerError("TLS certificate " + options_.cert_file + ": " + ec.message());
      ssl_.use_private_key_file(options_.key_file, asio::ssl::context::pem, ec);
      if (ec) throw WebServerError("TLS key " + options_.key_file + ": " + ec.message());
    }
    boost::system::error_code ec;
    const auto address = asio::ip::make_address(
        options_.address == "localhost" ? std::string("127.0.0.1") : options_.address, ec);
    if (ec) throw WebServerError("listen address '" + options_.address + "': " + ec.message());
    const tcp::endpoint endpoint(address, options_.port);
    acceptor_.open(endpoint.protocol(), ec);
    if (!ec) acceptor_.set_option(asio::socket_base::reuse_address(true), ec);
    if (!ec) acceptor_.bind(endpoint, ec);
    if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) {
      throw WebServerError("listen on " + options_.address + ":" + std::to_string(options_.port) +
                           ": " + ec.message());
    }
    port_ = acceptor_.local_endpoint().port();
  }

  void start() {
    accept();
    thread_ = std::thread([self = shared_from_this()] { self->io_.run(); });
  }

  void stop() {
    asio::post(io_, [self = shared_from_this()] {
      boost::system::error_code ec;
      self->acceptor_.close(ec);
      for (auto& [id, c] : self->clients_) c.close();
    });
    io_.stop();
    if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
  }

  unsigned short port() const noexcept { return port_; }

  void send(ClientId id, std::string text) {
    asio::post(io_, [self = shared_from_this(), id, t = std::move(text)]() mutable {
      if (auto it = self->clients_.find(id); it != self->clients_.end()) it->second.send(std::move(t));
    });
  }
  void broadcast(std::string text) {
    asio::post(io_, [self = shared_from_this(), t = std::move(text)] {
      for (auto& [id, c] : self->clients_) c.send(t);
    });
  }
  void close(ClientId id) {
    asio::post(io_, [self = shared_from_this(), id] {
      if (auto it = self->clients_.find(id); it != self->clients_.end()) it->second.close();
    });
  }

  // Called on the I/O thread by the sessions.
  ClientId add_client(Client c) {
    const ClientId id = ++next_id_;
    clients_.emplace(id, std::move(c));
    if (handlers_.on_open) handlers_.on_open(id);
    return id;
  }
  void remove_client(ClientId id) {
    if (clients_.erase(id) > 0 && handlers_.on_close) handlers_.on_close(id);
  }
  void message(ClientId id, const std::string& text) {
    if (handlers_.on_message) handlers_.on_message(id, text);
  }
  const WebServerOptions& options() const { return options_; }
  asio::ssl::context& ssl() { return ssl_; }

 private:
  void accept();

  WebServerOptions options_;
  WebHandlers handlers_;
  asio::io_context io_;
  asio::ssl::context ssl_;
  tcp::acceptor acceptor_;
  unsigned short port_ = 0;
  std::thread thread_;
  std::map<ClientId, Client> clients_;
  ClientId next_id_ = 0;
};

namespace {

template <class Stream>
class WsSession : public std::enable_shared_from_this<WsSession<Stream>> {
 public:
  WsSession(std::shared_ptr<WebServer::Impl> server, Stream&& stream)
      : server_(std::move(server)), ws_(std::move(stream)) {}

  template <class Body>
  void run(http::request<Body> request) {
    ws_.read_message_max(kMaxMessageBytes);
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.async_accept(request, [self = this->shared_from_this()](beast::error_code ec) {
      if (ec) return;
      auto weak = std::weak_ptr<WsSession>(self);
      self->id_ = self->server_->add_client(
          {[weak](std::string t) {
             if (auto s = weak.lock()) s->queue(std::move(t));
           },
           [weak] {
             if (auto s = weak.lock()) s->shut();
           }});
      self->read();
    });
  }

 private:
  void read() {
    ws_.async_read(buffer_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->server_->remove_client(self->id_);
        return;
      }
      self->server_->message(self->id_, beast::buffers_to_string(self->buffer_.data()));
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }
  void queue(std::string text) {
    outbox_.push_back(std::move(text));
    if (outbox_.size() == 1) write();
  }
  void write() {
    ws_.text(true);
    ws_.async_write(asio::buffer(outbox_.front()),
                    [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                      if (ec) return;
                      self->outbox_.pop_front();
                      if (!self->outbox_.empty()) self->write();
                    });
  }
  void shut() {
    ws_.async_close(websocket::close_code::going_away, [self = this->shared_from_this()](beast::error_code) {});
  }

  std::shared_ptr<WebServer::Impl> server_;
  websocket::stream<Stream> ws_;
  beast::flat_buffer buffer_;
  std::deque<std::string> outbox_;
  ClientId id_ = 0;
};

template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  HttpSession(std::shared_ptr<WebServer::Impl> server, Stream&& stream)
      : server_(std::move(server)), stream_(std::move(stream)) {}

  void run() { read(); }

 private:
  beast::tcp_stream& lowest() { return beast::get_lowest_layer(stream_); }

  void read() {
    request_ = {};
    lowest().expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, request_,
                     [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                       if (ec) return;
                       self->handle();
                     });
  }

  void handle() {
    if (websocket::is_upgrade(request_)) {
      lowest().expires_never();
      std::make_shared<WsSession<Stream>>(server_, std::move(stream_))->run(std::move(request_));
      return;
    }
    auto response = std::make_shared<http::response<http::string_body>>();
    response->version(request_.version());
    response->keep_alive(request_.keep_alive());
    response->set(http::field::server, "proxbase-companion");
    // Every asset comes from the robot: the app loads nothing from anywhere else.
    response->set("Content-Security-Policy",
                  "default-src 'self'; connect-src 'self'; img-src 'self' data:; "
                  "style-src 'self'; script-src 'self'; frame-ancestors 'none'");
    response->set("X-Content-Type-Options", "nosniff");
    response->set(http::field::cache_control, "no-cache");
    if (server_->options().tls) {
      response->set("Strict-Transport-Security", "max-age=31536000");
    }
    const auto file = request_.method() == http::verb::get || request_.method() == http::verb::head
                          ? resolve(server_->options().web_root, std::string(request_.target()))
                          : std::filesystem::path{};
    if (file.empty()) {
      response->result(request_.method() == http::verb::get ? http::status::not_found
                                                            : http::status::method_not_allowed);
      response->set(http::field::content_type, "text/plain");
      response->body() = "not found\n";
    } else {
      std::ifstream in(file, std::ios::binary);
      std::stringstream body;
      body << in.rdbuf();
      response->result(http::status::ok);
      response->set(http::field::content_type, content_type(file));
      if (request_.method() == http::verb::get) response->body() = body.str();
    }
    response->prepare_payload();
    http::async_write(stream_, *response,
                      [self = this->shared_from_this(), response](beast::error_code ec, std::size_t) {
                        if (ec || !response->keep_alive()) {
                          beast::error_code ignored;
                          self->lowest().socket().shutdown(tcp::socket::shutdown_send, ignored);
                          return;
                        }
                        self->read();
                      });
  }

  std::shared_ptr<WebServer::Impl> server_;
  Stream stream_;
  beast::flat_buffer buffer_;
  http::request<http::string_body> request_;
};

}  // namespace

void WebServer::Impl::accept() {
  acceptor_.async_accept([self = shared_from_this()](beast::error_code ec, tcp::socket socket) {
    if (ec) return;  // closed
    if (self->options_.tls) {
      auto stream = std::make_shared<beast::ssl_stream<beast::tcp_stream>>(
          beast::tcp_stream(std::move(socket)), self->ssl_);
      beast::get_lowest_layer(*stream).expires_after(std::chrono::seconds(30));
      stream->async_handshake(asio::ssl::stream_base::server,
                              [self, stream](beast::error_code hec) {
                                if (hec) return;
                                std::make_shared<HttpSession<beast::ssl_stream<beast::tcp_stream>>>(
                                    self, std::move(*stream))
                                    ->run();
                              });
    } else {
      std::make_shared<HttpSession<beast::tcp_stream>>(self, beast::tcp_stream(std::move(socket)))->run();
    }
    self->accept();
  });
}

WebServer::WebServer(WebServerOptions options, WebHandlers handlers)
    : impl_(std::make_shared<Impl>(std::move(options), std::move(handlers))) {
  impl_->start();
}

WebServer::~WebServer() { stop(); }

unsigned short WebServer::port() const noexcept { return impl_->port(); }
void WebServer::send(ClientId client, std::string text) { impl_->send(client, std::move(text)); }
void WebServer::broadcast(std::string text) { impl_->broadcast(std::move(text)); }
void WebServer::close(ClientId client) { impl_->close(client); }
void WebServer::stop() {
  if (impl_) impl_->stop();
}

}  // namespace proxbase::companion
