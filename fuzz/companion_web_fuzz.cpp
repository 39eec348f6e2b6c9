// libFuzzer harness: the companion's HTTP/WebSocket layer (companion/http_policy.hpp
// check_request, make_response, resolve_static, host_allowed/origin_allowed through them; then
// messages.hpp parse_message) on the bytes a client sends on one connection, as the server's
// session does them (web_server.cpp): requests read with an 8 KB header limit and no body,
// answered while they keep the connection alive; a read error answered with a 400; an upgrade
// accepted as a WebSocket that reads messages of at most 16 KB until an error. A Beast test
// stream is the socket: the input is appended to the server's end, whose remote end is closed
// (the server reads the input, then end of stream); what the server writes goes to the client
// end, unread.
// Policy: plain HTTP on port 8443, hosts localhost, 127.0.0.1 and robot.local, the web root
// companion/web.
// Oracles: every response has the security headers; a 200 only to kServe, with a GET or HEAD
// whose target resolve_static() finds under the web root; a refused Host or Origin is a 403;
// resolve_static() of every request target is empty or a regular file strictly under the root;
// a WebSocket message is never longer than read_message_max; parse_message() refusals have a
// reason.
#include <boost/beast/_experimental/test/stream.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

#include "fuzz_check.hpp"
#include "proxbase/companion/http_policy.hpp"
#include "proxbase/companion/messages.hpp"
#include "proxbase/companion/web_server.hpp"

namespace pc = proxbase::companion;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace fs = std::filesystem;

namespace {

const std::size_t kMaxMessageBytes = pc::WebLimits{}.max_message_bytes;  // as the server reads

boost::asio::io_context* ioc = nullptr;
pc::HttpPolicy* policy = nullptr;

// Strictly below root, by path components (root and p canonical).
bool strictly_under(const fs::path& root, const fs::path& p) {
  auto r = root.begin(), q = p.begin();
  for (; r != root.end(); ++r, ++q) {
    if (q == p.end() || *r != *q) return false;
  }
  return q != p.end();
}

void check_resolved(const fs::path& file, std::string_view target) {
  if (file.empty()) return;
  std::error_code ec;
  FUZZ_CHECK(strictly_under(policy->web_root, file), std::string(target).c_str());
  FUZZ_CHECK(fs::is_regular_file(file, ec), std::string(target).c_str());
}

std::string_view sv(beast::string_view v) {
  return {v.data(), v.size()};
}

void check_response(const http::request<http::string_body>& req, pc::RequestVerdict verdict,
                    const http::response<http::string_body>& res) {
  for (const char* h : {"Content-Security-Policy", "X-Content-Type-Options", "Referrer-Policy",
                        "Permissions-Policy", "Cross-Origin-Opener-Policy"}) {
    FUZZ_CHECK(res.find(h) != res.end(), h);
  }
  if (verdict == pc::RequestVerdict::kBadHost || verdict == pc::RequestVerdict::kForeignOrigin) {
    FUZZ_CHECK(res.result() == http::status::forbidden, "a refused Host or Origin is not a 403");
  }
  if (res.result() != http::status::ok) return;
  FUZZ_CHECK(verdict == pc::RequestVerdict::kServe, "a 200 to a request that is not kServe");
  FUZZ_CHECK(req.method() == http::verb::get || req.method() == http::verb::head,
             "a 200 to neither GET nor HEAD");
  const fs::path file = pc::resolve_static(policy->web_root, sv(req.target()));
  FUZZ_CHECK(!file.empty(), "a 200 for a target that names no file under the web root");
  check_resolved(file, sv(req.target()));
}

void websocket_session(beast::test::stream& server, const http::request<http::string_body>& req) {
  websocket::stream<beast::test::stream&> ws(server);
  ws.read_message_max(kMaxMessageBytes);
  beast::error_code ec;
  ws.accept(req, ec);
  if (ec) return;
  beast::flat_buffer buffer;
  while (true) {
    ws.read(buffer, ec);
    if (ec) return;
    FUZZ_CHECK(buffer.size() <= kMaxMessageBytes, "a message longer than read_message_max");
    if (ws.got_text()) {
      const auto data = buffer.cdata();
      const pc::ParseResult r =
          pc::parse_message(std::string_view(static_cast<const char*>(data.data()), data.size()));
      FUZZ_CHECK(r.message || !r.error.empty(), "a refusal without a reason");
    }
    buffer.consume(buffer.size());
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::error_code ec;
  const fs::path root = fs::canonical(PROXBASE_SOURCE_DIR "/companion/web", ec);
  if (ec) {
    std::fprintf(stderr, "companion_web_fuzz: no web root %s/companion/web: %s\n",
                 PROXBASE_SOURCE_DIR, ec.message().c_str());
    std::abort();
  }
  ioc = new boost::asio::io_context(1);
  policy = new pc::HttpPolicy{false, 8443, {"localhost", "127.0.0.1", "robot.local"}, root};
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  beast::test::stream server(*ioc), client(*ioc);
  server.connect(client);
  server.append(beast::string_view(reinterpret_cast<const char*>(data), size));
  server.close_remote();  // after the input, the server reads end of stream

  beast::flat_buffer buffer;
  while (true) {
    http::request_parser<http::string_body> parser;
    parser.header_limit(8 * 1024);
    parser.body_limit(0);
    beast::error_code ec;
    http::read(server, buffer, parser, ec);
    if (ec == http::error::end_of_stream) return 0;
    if (ec) {  // what the server answers to a request it cannot read
      const http::request<http::string_body> none;
      const auto res = pc::make_response(*policy, none, pc::RequestVerdict::kBadRequest);
      check_response(none, pc::RequestVerdict::kBadRequest, res);
      FUZZ_CHECK(res.result() == http::status::bad_request, "an unreadable request is not a 400");
      return 0;
    }
    const http::request<http::string_body> req = parser.release();
    check_resolved(pc::resolve_static(policy->web_root, sv(req.target())), sv(req.target()));
    const pc::RequestVerdict verdict = pc::check_request(*policy, req);
    if (verdict == pc::RequestVerdict::kUpgrade) {
      // The bytes after the request (read into `buffer` with it) are the client's first frames.
      std::string rest = beast::buffers_to_string(buffer.data());
      rest += beast::buffers_to_string(server.buffer().data());
      server.clear();
      server.append(rest);
      websocket_session(server, req);
      return 0;
    }
    auto res = pc::make_response(*policy, req, verdict);
    check_response(req, verdict, res);
    http::write(server, res, ec);
    FUZZ_CHECK(!ec, ec.message().c_str());
    client.clear();
    if (!res.keep_alive()) return 0;
  }
}
