#include "proxbase/companion/web_server.hpp"

#include <utility>  // Boost 1.74's asio/awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <openssl/ssl.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <deque>
#include <map>
#include <optional>
#include <thread>

#include "proxbase/companion/http_policy.hpp"
#include "token_bucket.hpp"

namespace proxbase::companion {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using SteadyClock = std::chrono::steady_clock;

bool is_loopback_address(const std::string& a) {
  if (a == "localhost" || a == "::1") return true;
  boost::system::error_code ec;
  const auto ip = asio::ip::make_address(a, ec);
  return !ec && ip.is_loopback();
}

namespace {

// TLS 1.2 suites: forward secrecy and AEAD only (no CBC, no RSA key exchange); TLS 1.3's are
// all AEAD.
constexpr const char* kTls12Ciphers =
    "ECDHE-ECDSA-AES128-GCM-SHA256:ECDHE-RSA-AES128-GCM-SHA256:ECDHE-ECDSA-AES256-GCM-SHA384:"
    "ECDHE-RSA-AES256-GCM-SHA384:ECDHE-ECDSA-CHACHA20-POLY1305:ECDHE-RSA-CHACHA20-POLY1305";

// Something that holds a connection's socket and can close it at once.
class Killable {
 public:
  virtual ~Killable() = default;
  virtual void kill() = 0;
};

}  // namespace

class WebServer::Impl : public std::enable_shared_from_this<WebServer::Impl> {
 public:
  struct Client {
    std::function<void(std::string)> send;
    std::function<void()> close;
  };
  // One accepted TCP connection, whatever it carries by now (TLS handshake, HTTP, WebSocket).
  struct Conn {
    std::string address;
    SteadyClock::time_point opened;
    bool websocket = false;
    std::weak_ptr<Killable> holder;
  };
  // Frees the connection's place in the counts when its last holder goes (or at once on evict).
  struct Slot {
    Slot(std::shared_ptr<Impl> s, std::uint64_t i) : server(std::move(s)), id(i) {}
    ~Slot() { server->release(id); }
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    std::shared_ptr<Impl> server;
    std::uint64_t id;
  };

  Impl(WebServerOptions o, WebHandlers h)
      : options_(std::move(o)), handlers_(std::move(h)), ssl_(asio::ssl::context::tls_server),
        acceptor_(io_), tick_(io_), backoff_timer_(io_) {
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
                       asio::ssl::context::no_tlsv1_1 | asio::ssl::context::no_compression);
      SSL_CTX_set_min_proto_version(ssl_.native_handle(), TLS1_2_VERSION);
      if (SSL_CTX_set_cipher_list(ssl_.native_handle(), kTls12Ciphers) != 1) {
        throw WebServerError("TLS: the AEAD cipher suites are not available in this OpenSSL");
      }
      SSL_CTX_set_options(ssl_.native_handle(), SSL_OP_CIPHER_SERVER_PREFERENCE | SSL_OP_NO_RENEGOTIATION);
      ssl_.use_certificate_chain_file(options_.cert_file, ec);
      if (ec) throw WebServerError("TLS certificate " + options_.cert_file + ": " + ec.message());
      ssl_.use_private_key_file(options_.key_file, asio::ssl::context::pem, ec);
      if (ec) throw WebServerError("TLS key " + options_.key_file + ": " + ec.message());
      policy_.hosts = certificate_hosts(options_.cert_file);
      if (policy_.hosts.empty()) throw WebServerError("TLS certificate " + options_.cert_file + ": no names on it");
    } else {
      policy_.hosts = {"localhost", "127.0.0.1", "::1"};
      if (options_.address != "0.0.0.0" && options_.address != "::") add_host(policy_, options_.address);
    }
    for (const auto& name : options_.extra_hosts) add_host(policy_, name);
    policy_.tls = options_.tls;
    policy_.web_root = options_.web_root;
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
    policy_.port = port_;
  }

  void start() {
    accept();
    schedule_tick();
    thread_ = std::thread([self = shared_from_this()] { self->io_.run(); });
  }

  void stop() {
    if (stopped_.exchange(true)) return;
    asio::post(io_, [self = shared_from_this()] {
      boost::system::error_code ec;
      self->acceptor_.close(ec);
      self->tick_.cancel();
      self->backoff_timer_.cancel();
      for (auto& [id, c] : self->conns_) {
        if (auto holder = c.holder.lock()) holder->kill();
      }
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
      // A client dropped while sending leaves the map: iterate over a copy of the ids.
      std::vector<ClientId> ids;
      for (const auto& [id, c] : self->clients_) ids.push_back(id);
      for (const ClientId id : ids)
        if (auto it = self->clients_.find(id); it != self->clients_.end()) it->second.send(t);
    });
  }
  void close(ClientId id) {
    asio::post(io_, [self = shared_from_this(), id] {
      if (auto it = self->clients_.find(id); it != self->clients_.end()) it->second.close();
    });
  }
  void post(std::function<void()> fn) { asio::post(io_, std::move(fn)); }

  // --- on the I/O thread, called by the sessions ----------------------------------------------
  ClientId add_client(Client c, std::uint64_t conn, const std::string& address) {
    const ClientId id = ++next_client_;
    clients_.emplace(id, std::move(c));
    if (auto it = conns_.find(conn); it != conns_.end()) it->second.websocket = true;
    ++stat_websockets_;
    if (handlers_.on_open) handlers_.on_open(id, ClientInfo{address});
    return id;
  }
  void remove_client(ClientId id) {
    if (clients_.erase(id) > 0) {
      --stat_websockets_;
      if (handlers_.on_close) handlers_.on_close(id);
    }
  }
  void message(ClientId id, std::string_view text, bool binary) {
    if (handlers_.on_message && clients_.count(id)) handlers_.on_message(id, text, binary);
  }
  void holder(std::uint64_t conn, std::weak_ptr<Killable> h) {
    if (auto it = conns_.find(conn); it != conns_.end()) it->second.holder = std::move(h);
  }
  void release(std::uint64_t conn) {
    const auto it = conns_.find(conn);
    if (it == conns_.end()) return;
    if (auto a = by_address_.find(it->second.address); a != by_address_.end() && --a->second == 0) by_address_.erase(a);
    conns_.erase(it);
    stat_open_ = conns_.size();
  }

  const WebServerOptions& options() const { return options_; }
  const HttpPolicy& policy() const { return policy_; }
  asio::ssl::context& ssl() { return ssl_; }

  struct Counters {
    std::atomic<std::uint64_t> accepted{0}, accept_errors{0}, evicted{0}, refused_per_address{0};
    std::atomic<std::uint64_t> refused_host{0}, refused_origin{0}, dropped_slow{0}, too_big{0}, paced{0};
  } counters;
  std::atomic<std::size_t> stat_open_{0}, stat_websockets_{0};

 private:
  void accept();
  void admit(tcp::socket socket);
  std::optional<std::uint64_t> victim(const std::string* only_address, bool websockets_too) const;
  bool evict(std::optional<std::uint64_t> id);
  void schedule_tick() {
    tick_.expires_after(options_.tick);
    tick_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
      if (ec || self->stopped_) return;
      if (self->handlers_.on_tick) self->handlers_.on_tick();
      self->schedule_tick();
    });
  }

  WebServerOptions options_;
  WebHandlers handlers_;
  HttpPolicy policy_;
  asio::io_context io_;
  asio::ssl::context ssl_;
  tcp::acceptor acceptor_;
  asio::steady_timer tick_, backoff_timer_;
  std::chrono::milliseconds backoff_{0};
  SteadyClock::time_point last_accept_log_{};
  unsigned short port_ = 0;
  std::thread thread_;
  std::atomic<bool> stopped_{false};
  std::map<ClientId, Client> clients_;
  ClientId next_client_ = 0;
  std::map<std::uint64_t, Conn> conns_;
  std::map<std::string, std::size_t> by_address_;
  std::map<std::string, TokenBucket> accept_budget_;  // new connections, per address
  std::uint64_t next_conn_ = 0;
};

namespace {

using Impl = WebServer::Impl;

template <class Stream>
class WsSession final : public Killable, public std::enable_shared_from_this<WsSession<Stream>> {
 public:
  WsSession(std::shared_ptr<Impl> server, std::shared_ptr<Impl::Slot> slot, std::string address, Stream&& stream)
      : server_(std::move(server)), slot_(std::move(slot)), address_(std::move(address)),
        ws_(std::move(stream)), close_timer_(ws_.get_executor()), pace_timer_(ws_.get_executor()),
        budget_(static_cast<double>(server_->options().limits.max_messages_per_second),
                static_cast<double>(server_->options().limits.max_messages_per_second)) {}

  template <class Body>
  void run(http::request<Body> request) {
    server_->holder(slot_->id, this->weak_from_this());
    const auto& limits = server_->options().limits;
    ws_.read_message_max(limits.max_message_bytes);
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::server, "proxbase-companion");
    }));
    ws_.async_accept(request, [self = this->shared_from_this()](beast::error_code ec) {
      if (ec) return;
      auto weak = std::weak_ptr<WsSession>(self);
      self->id_ = self->server_->add_client(
          {[weak](std::string t) {
             if (auto s = weak.lock()) s->queue(std::move(t));
           },
           [weak] {
             if (auto s = weak.lock()) s->shut();
           }},
          self->slot_->id, self->address_);
      self->read();
    });
  }

  void kill() override {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
    pace_timer_.cancel();
  }

 private:
  void read() {
    ws_.async_read(buffer_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        if (ec == websocket::error::message_too_big) ++self->server_->counters.too_big;
        self->server_->remove_client(self->id_);
        return;
      }
      const auto data = self->buffer_.cdata();
      self->server_->message(self->id_,
                             std::string_view(static_cast<const char*>(data.data()), data.size()),
                             !self->ws_.got_text());
      self->buffer_.consume(self->buffer_.size());
      self->paced_read();
    });
  }
  // Flow control: a connection gets at most max_messages_per_second read (a burst of as many),
  // so one flooding client takes a bounded share of this thread, whatever it writes; the rest
  // waits in its own socket (and then in its sender's).
  void paced_read() {
    if (budget_.take()) {
      read();
      return;
    }
    ++server_->counters.paced;
    pace_timer_.expires_after(budget_.until_one());
    pace_timer_.async_wait([self = this->shared_from_this()](beast::error_code ec) {
      if (!ec) self->paced_read();
    });
  }
  void queue(std::string text) {
    if (dropped_) return;
    const auto& limits = server_->options().limits;
    const auto now = SteadyClock::now();
    if (outbox_bytes_ + text.size() > limits.max_outbox_bytes ||
        (!outbox_.empty() && now - head_since_ > limits.write_stall)) {
      // A client that does not read: dropped, its output freed; it may connect again.
      dropped_ = true;
      ++server_->counters.dropped_slow;
      std::fprintf(stderr, "proxbase-companion: dropped a client at %s that does not read (%zu bytes queued)\n",
                   address_.c_str(), outbox_bytes_);
      outbox_.clear();
      outbox_bytes_ = 0;
      server_->remove_client(id_);
      kill();
      return;
    }
    outbox_bytes_ += text.size();
    outbox_.push_back(std::move(text));
    if (outbox_.size() == 1) {
      head_since_ = now;
      write();
    }
  }
  void write() {
    ws_.text(true);
    ws_.async_write(asio::buffer(outbox_.front()),
                    [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                      if (ec || self->outbox_.empty()) return;
                      self->outbox_bytes_ -= self->outbox_.front().size();
                      self->outbox_.pop_front();
                      self->head_since_ = SteadyClock::now();
                      if (!self->outbox_.empty()) self->write();
                    });
  }
  // The server closes this client (a revoked tablet): no message reaches the handlers from now;
  // the close handshake gets a second, then the socket is closed.
  void shut() {
    server_->remove_client(id_);
    ws_.async_close(websocket::close_code::policy_error, [self = this->shared_from_this()](beast::error_code) {});
    close_timer_.expires_after(std::chrono::seconds(1));
    close_timer_.async_wait([self = this->shared_from_this()](beast::error_code) { self->kill(); });
  }

  std::shared_ptr<Impl> server_;
  std::shared_ptr<Impl::Slot> slot_;
  std::string address_;
  websocket::stream<Stream> ws_;
  asio::steady_timer close_timer_, pace_timer_;
  TokenBucket budget_;  // messages read
  beast::flat_buffer buffer_;
  std::deque<std::string> outbox_;
  std::size_t outbox_bytes_ = 0;
  SteadyClock::time_point head_since_{};
  bool dropped_ = false;
  ClientId id_ = 0;
};

template <class Stream>
class HttpSession final : public Killable, public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  HttpSession(std::shared_ptr<Impl> server, std::shared_ptr<Impl::Slot> slot, std::string address, Stream&& stream)
      : server_(std::move(server)), slot_(std::move(slot)), address_(std::move(address)), stream_(std::move(stream)) {}

  void run() {
    server_->holder(slot_->id, this->weak_from_this());
    read();
  }
  void kill() override {
    beast::error_code ec;
    lowest().socket().close(ec);
  }

 private:
  beast::tcp_stream& lowest() { return beast::get_lowest_layer(stream_); }

  void read() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    parser_->body_limit(0);  // the app sends no bodies
    lowest().expires_after(server_->options().limits.request_timeout);
    http::async_read(stream_, buffer_, *parser_,
                     [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                       if (ec) {
                         if (ec == http::error::end_of_stream || ec == beast::error::timeout) {
                           self->kill();
                           return;
                         }
                         self->respond_bad();
                         return;
                       }
                       self->handle();
                     });
  }

  void respond_bad() {
    http::request<http::string_body> none;
    auto response = std::make_shared<http::response<http::string_body>>(
        make_response(server_->policy(), none, RequestVerdict::kBadRequest));
    response->keep_alive(false);
    write(response);
  }

  void handle() {
    request_ = parser_->release();
    const RequestVerdict verdict = check_request(server_->policy(), request_);
    if (verdict == RequestVerdict::kUpgrade) {
      lowest().expires_never();
      std::make_shared<WsSession<Stream>>(server_, slot_, address_, std::move(stream_))->run(std::move(request_));
      return;
    }
    if (verdict == RequestVerdict::kBadHost) ++server_->counters.refused_host;
    if (verdict == RequestVerdict::kForeignOrigin) ++server_->counters.refused_origin;
    write(std::make_shared<http::response<http::string_body>>(make_response(server_->policy(), request_, verdict)));
  }

  void write(std::shared_ptr<http::response<http::string_body>> response) {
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

  std::shared_ptr<Impl> server_;
  std::shared_ptr<Impl::Slot> slot_;
  std::string address_;
  Stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  http::request<http::string_body> request_;
};

// The TLS handshake of one connection, killable while it lasts.
class TlsHandshake final : public Killable, public std::enable_shared_from_this<TlsHandshake> {
 public:
  using Stream = beast::ssl_stream<beast::tcp_stream>;
  TlsHandshake(std::shared_ptr<Impl> server, std::shared_ptr<Impl::Slot> slot, std::string address, tcp::socket s)
      : server_(std::move(server)), slot_(std::move(slot)), address_(std::move(address)),
        stream_(beast::tcp_stream(std::move(s)), server_->ssl()) {}
  void run() {
    server_->holder(slot_->id, weak_from_this());
    beast::get_lowest_layer(stream_).expires_after(server_->options().limits.request_timeout);
    stream_.async_handshake(asio::ssl::stream_base::server, [self = shared_from_this()](beast::error_code ec) {
      if (ec) {
        self->kill();
        return;
      }
      std::make_shared<HttpSession<Stream>>(self->server_, self->slot_, self->address_, std::move(self->stream_))->run();
    });
  }
  void kill() override {
    beast::error_code ec;
    beast::get_lowest_layer(stream_).socket().close(ec);
  }

 private:
  std::shared_ptr<Impl> server_;
  std::shared_ptr<Impl::Slot> slot_;
  std::string address_;
  Stream stream_;
};

bool out_of_descriptors(const boost::system::error_code& ec) {
  return ec.value() == EMFILE || ec.value() == ENFILE || ec.value() == ENOBUFS || ec.value() == ENOMEM;
}

}  // namespace

// The victim when a place must be made: a connection that is not (yet) a WebSocket if there is
// one (bare TCP, a TLS handshake, HTTP: cheap to redo, and what a flood is made of), from the
// address holding the most such, the oldest of them; else a WebSocket from the address holding
// the most, the newest (a page open for long is the person's). So an address's first
// connection goes only when every address has no more than one.
std::optional<std::uint64_t> WebServer::Impl::victim(const std::string* only_address, bool websockets_too) const {
  for (const bool ws : {false, true}) {
    if (ws && !websockets_too) break;
    std::map<std::string, std::size_t> count;
    for (const auto& [id, c] : conns_)
      if (c.websocket == ws && (!only_address || c.address == *only_address)) ++count[c.address];
    std::optional<std::uint64_t> best;
    std::size_t best_count = 0;
    SteadyClock::time_point best_at{};
    for (const auto& [id, c] : conns_) {
      if (c.websocket != ws || (only_address && c.address != *only_address)) continue;
      const std::size_t n = count[c.address];
      const bool better = !best || n > best_count ||
                          (n == best_count && (ws ? c.opened > best_at : c.opened < best_at));
      if (better) best = id, best_count = n, best_at = c.opened;
    }
    if (best) return best;
  }
  return std::nullopt;
}

bool WebServer::Impl::evict(std::optional<std::uint64_t> id) {
  if (!id) return false;
  auto holder = conns_[*id].holder.lock();
  release(*id);  // its place is free now; the socket closes below
  if (holder) holder->kill();
  ++counters.evicted;
  return true;
}

void WebServer::Impl::accept() {
  acceptor_.async_accept([self = shared_from_this()](beast::error_code ec, tcp::socket socket) {
    if (self->stopped_ || !self->acceptor_.is_open()) return;
    if (ec) {
      ++self->counters.accept_errors;
      const auto now = SteadyClock::now();
      if (now - self->last_accept_log_ > std::chrono::seconds(10)) {
        self->last_accept_log_ = now;
        std::fprintf(stderr, "proxbase-companion: accept: %s (%zu connections open); backing off\n",
                     ec.message().c_str(), self->conns_.size());
      }
      std::chrono::milliseconds wait;
      if (out_of_descriptors(ec) && self->evict(self->victim(nullptr, true))) {
        wait = std::chrono::milliseconds(5);  // a descriptor is being freed: try again at once
      } else {
        self->backoff_ = std::min(self->options_.limits.accept_backoff_max,
                                  std::max(std::chrono::milliseconds(20), self->backoff_ * 2));
        wait = self->backoff_;
      }
      self->backoff_timer_.expires_after(wait);
      self->backoff_timer_.async_wait([self](boost::system::error_code tec) {
        if (!tec && !self->stopped_) self->accept();
      });
      return;
    }
    self->backoff_ = std::chrono::milliseconds(0);
    self->admit(std::move(socket));
    self->accept();
  });
}

void WebServer::Impl::admit(tcp::socket socket) {
  boost::system::error_code ec;
  const auto remote = socket.remote_endpoint(ec);
  if (ec) return;  // already gone
  std::string address = remote.address().to_string();
  const auto& limits = options_.limits;
  // New connections per address and second (a burst of as many): a client opening and closing
  // without pause is closed at once, before any work is spent on it. An address's first
  // connection is always within its budget.
  if (accept_budget_.size() > 4096) accept_budget_.clear();
  const double rate = static_cast<double>(limits.max_new_connections_per_second);
  if (!accept_budget_.try_emplace(address, rate, rate).first->second.take()) {
    ++counters.refused_per_address;
    socket.close(ec);
    return;
  }
  if (const auto it = by_address_.find(address);
      it != by_address_.end() && it->second >= limits.max_per_address && !evict(victim(&address, false))) {
    ++counters.refused_per_address;  // this address has max_per_address WebSockets open already
    socket.close(ec);
    return;
  }
  while (conns_.size() >= limits.max_connections && evict(victim(nullptr, true))) {
  }
  ++counters.accepted;
  const std::uint64_t id = ++next_conn_;
  conns_[id] = Conn{address, SteadyClock::now(), false, {}};
  ++by_address_[address];
  stat_open_ = conns_.size();
  auto slot = std::make_shared<Slot>(shared_from_this(), id);
  socket.set_option(tcp::no_delay(true), ec);
  // A fixed send buffer: what the kernel holds for a client that does not read is bounded too
  // (autotuning would grow it to megabytes), and the outbox limit is reached in seconds.
  socket.set_option(asio::socket_base::send_buffer_size(static_cast<int>(limits.socket_send_buffer)), ec);
  if (options_.tls) {
    std::make_shared<TlsHandshake>(shared_from_this(), std::move(slot), std::move(address), std::move(socket))->run();
  } else {
    std::make_shared<HttpSession<beast::tcp_stream>>(shared_from_this(), std::move(slot), std::move(address),
                                                     beast::tcp_stream(std::move(socket)))
        ->run();
  }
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
void WebServer::post(std::function<void()> fn) { impl_->post(std::move(fn)); }
const std::vector<std::string>& WebServer::hosts() const noexcept { return impl_->policy().hosts; }
WebServerStats WebServer::stats() const {
  const auto& c = impl_->counters;
  WebServerStats s;
  s.accepted = c.accepted;
  s.accept_errors = c.accept_errors;
  s.evicted = c.evicted;
  s.refused_per_address = c.refused_per_address;
  s.refused_host = c.refused_host;
  s.refused_origin = c.refused_origin;
  s.dropped_slow = c.dropped_slow;
  s.too_big = c.too_big;
  s.paced = c.paced;
  s.open_connections = impl_->stat_open_;
  s.websockets = impl_->stat_websockets_;
  return s;
}
void WebServer::stop() {
  if (impl_) impl_->stop();
}

}  // namespace proxbase::companion
