#include "proxbase/companion/http_policy.hpp"

#include <openssl/pem.h>
#include <openssl/x509v3.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <boost/asio/ip/address.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

namespace proxbase::companion {

namespace http = boost::beast::http;

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool known_host(const HttpPolicy& p, std::string_view name) {
  if (name.empty()) return false;
  const std::string n = lower(name);
  return std::find(p.hosts.begin(), p.hosts.end(), n) != p.hosts.end();
}

// Splits "name[:port]" / "[v6][:port]" into name and port text (empty when absent). False when
// malformed.
bool split_host_port(std::string_view hp, std::string_view& name, std::string_view& port) {
  if (hp.empty()) return false;
  if (hp.front() == '[') {
    const auto close = hp.find(']');
    if (close == std::string_view::npos) return false;
    name = hp.substr(1, close - 1);
    const auto rest = hp.substr(close + 1);
    if (rest.empty()) {
      port = {};
      return true;
    }
    if (rest.front() != ':') return false;
    port = rest.substr(1);
  } else {
    const auto colon = hp.find(':');
    name = hp.substr(0, colon);
    port = colon == std::string_view::npos ? std::string_view{} : hp.substr(colon + 1);
    if (port.find(':') != std::string_view::npos) return false;
  }
  if (!port.empty() && (port.size() > 5 || !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; })))
    return false;
  return true;
}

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

bool under(const std::filesystem::path& root, const std::filesystem::path& p) {
  auto r = root.begin(), q = p.begin();
  for (; r != root.end(); ++r, ++q) {
    if (q == p.end() || *r != *q) return false;
  }
  return q != p.end();  // strictly below the root
}

}  // namespace

void add_host(HttpPolicy& policy, std::string_view name) { policy.hosts.push_back(lower(name)); }

std::vector<std::string> certificate_hosts(const std::string& cert_file) {
  std::vector<std::string> out;
  FILE* f = std::fopen(cert_file.c_str(), "r");
  if (f == nullptr) return out;
  X509* x = PEM_read_X509(f, nullptr, nullptr, nullptr);
  std::fclose(f);
  if (x == nullptr) return out;
  auto* names = static_cast<GENERAL_NAMES*>(X509_get_ext_d2i(x, NID_subject_alt_name, nullptr, nullptr));
  for (int i = 0; names != nullptr && i < sk_GENERAL_NAME_num(names); ++i) {
    const GENERAL_NAME* g = sk_GENERAL_NAME_value(names, i);
    if (g->type == GEN_DNS) {
      const auto* s = reinterpret_cast<const char*>(ASN1_STRING_get0_data(g->d.dNSName));
      out.push_back(lower(std::string_view(s, static_cast<std::size_t>(ASN1_STRING_length(g->d.dNSName)))));
    } else if (g->type == GEN_IPADD) {
      const unsigned char* b = ASN1_STRING_get0_data(g->d.iPAddress);
      const int n = ASN1_STRING_length(g->d.iPAddress);
      if (n == 4) {
        out.push_back(boost::asio::ip::address_v4({b[0], b[1], b[2], b[3]}).to_string());
      } else if (n == 16) {
        boost::asio::ip::address_v6::bytes_type bytes{};
        std::copy(b, b + 16, bytes.begin());
        out.push_back(boost::asio::ip::address_v6(bytes).to_string());
      }
    }
  }
  GENERAL_NAMES_free(names);
  X509_free(x);
  return out;
}

bool host_allowed(const HttpPolicy& policy, std::string_view host_header) noexcept {
  try {
    std::string_view name, port;
    return split_host_port(host_header, name, port) && known_host(policy, name);
  } catch (...) {
    return false;
  }
}

bool origin_allowed(const HttpPolicy& policy, std::string_view origin) noexcept {
  try {
    const std::string_view scheme = policy.tls ? "https://" : "http://";
    if (origin.size() <= scheme.size() || lower(origin.substr(0, scheme.size())) != scheme) return false;
    std::string_view name, port;
    if (!split_host_port(origin.substr(scheme.size()), name, port) || !known_host(policy, name)) return false;
    const unsigned short default_port = policy.tls ? 443 : 80;
    if (port.empty()) return policy.port == default_port;
    return std::stoul(std::string(port)) == policy.port;
  } catch (...) {
    return false;
  }
}

std::filesystem::path resolve_static(const std::filesystem::path& root, std::string_view target) {
  if (const auto q = target.find_first_of("?#"); q != std::string_view::npos) target = target.substr(0, q);
  if (target.empty() || target.front() != '/' || target.size() > 256) return {};
  if (target == "/") target = "/index.html";
  std::filesystem::path rel;
  std::string_view rest = target.substr(1);
  while (true) {
    const auto slash = rest.find('/');
    const std::string_view part = rest.substr(0, slash);
    if (part.empty() || part == "." || part == ".." || part.find('\\') != std::string_view::npos ||
        part.find('\0') != std::string_view::npos || part.find('%') != std::string_view::npos) {
      return {};
    }
    rel /= std::string(part);
    if (slash == std::string_view::npos) break;
    rest = rest.substr(slash + 1);
  }
  std::error_code ec;
  const auto p = std::filesystem::canonical(root / rel, ec);
  if (ec || !under(root, p) || !std::filesystem::is_regular_file(p, ec)) return {};
  return p;
}

namespace {
std::string_view sv(boost::beast::string_view v) { return {v.data(), v.size()}; }
}  // namespace

RequestVerdict check_request(const HttpPolicy& policy, const http::request<http::string_body>& req) {
  const auto host = req.find(http::field::host);
  if (host == req.end() || !host_allowed(policy, sv(host->value()))) return RequestVerdict::kBadHost;
  const auto origin = req.find(http::field::origin);
  if (origin != req.end() && !origin_allowed(policy, sv(origin->value()))) return RequestVerdict::kForeignOrigin;
  if (boost::beast::websocket::is_upgrade(req)) return RequestVerdict::kUpgrade;
  return RequestVerdict::kServe;
}

http::response<http::string_body> make_response(const HttpPolicy& policy, const http::request<http::string_body>& req,
                                                RequestVerdict verdict) {
  http::response<http::string_body> res;
  res.version(req.version());
  res.keep_alive(req.keep_alive() && verdict == RequestVerdict::kServe);
  res.set(http::field::server, "proxbase-companion");
  // Every asset comes from the robot: the app loads nothing from anywhere else.
  res.set("Content-Security-Policy",
          "default-src 'self'; connect-src 'self'; img-src 'self' data:; "
          "style-src 'self'; script-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'self'");
  res.set("X-Content-Type-Options", "nosniff");
  res.set("Referrer-Policy", "no-referrer");
  // The camera-AR view needs WebXR (and the camera through it); nothing else is used.
  res.set("Permissions-Policy",
          "xr-spatial-tracking=(self), camera=(self), microphone=(), geolocation=(), usb=(), serial=(), "
          "bluetooth=(), payment=(), interest-cohort=()");
  res.set("Cross-Origin-Opener-Policy", "same-origin");
  res.set("Cross-Origin-Resource-Policy", "same-origin");
  res.set(http::field::cache_control, "no-cache");
  if (policy.tls) res.set("Strict-Transport-Security", "max-age=31536000");
  const auto text = [&](http::status s, const char* body) {
    res.result(s);
    res.set(http::field::content_type, "text/plain; charset=utf-8");
    res.body() = body;
  };
  switch (verdict) {
    case RequestVerdict::kBadHost: text(http::status::forbidden, "not this robot's name\n"); break;
    case RequestVerdict::kForeignOrigin: text(http::status::forbidden, "another site's page may not use the robot\n"); break;
    case RequestVerdict::kBadRequest: text(http::status::bad_request, "bad request\n"); break;
    case RequestVerdict::kUpgrade: text(http::status::bad_request, "not a WebSocket\n"); break;
    case RequestVerdict::kServe: {
      const bool get = req.method() == http::verb::get, head = req.method() == http::verb::head;
      if (!get && !head) {
        text(http::status::method_not_allowed, "method not allowed\n");
        res.set(http::field::allow, "GET, HEAD");
        break;
      }
      const auto file = resolve_static(policy.web_root, std::string_view(req.target().data(), req.target().size()));
      std::ifstream in;
      if (!file.empty()) in.open(file, std::ios::binary);
      if (file.empty() || !in) {
        text(http::status::not_found, "not found\n");
        break;
      }
      std::stringstream body;
      body << in.rdbuf();
      res.result(http::status::ok);
      res.set(http::field::content_type, content_type(file));
      if (get) {
        res.body() = body.str();
      } else {
        res.content_length(body.str().size());
        res.prepare_payload();
        return res;
      }
      break;
    }
  }
  res.prepare_payload();
  return res;
}

}  // namespace proxbase::companion
