// What the companion's web server answers to a request, apart from the sockets: which hosts and
// origins are the robot's own, which file a path names, and the response with its security
// headers. Pure functions of the request and the policy (the fuzz harness drives them with any
// bytes a client could send).
//
// Host and Origin: the robot's own names are those on its TLS certificate (the host's name,
// name.local, localhost and its addresses), or, on plain HTTP (tests), the listen address and
// the loopback names. A request whose Host is not one of them is refused (a DNS-rebinding page
// would name its own host); a request or WebSocket upgrade carrying an Origin that is not
// scheme://own-name[:our port] is refused with 403 (another site's page in the person's browser).
// A request with no Origin is not from another site's page (browsers send one on every
// WebSocket and cross-origin request) and is served.
#pragma once

#include <boost/beast/http.hpp>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace proxbase::companion {

struct HttpPolicy {
  bool tls = true;
  unsigned short port = 0;           // the port we serve on (the Origin must name it)
  std::vector<std::string> hosts;    // lower case names and addresses (IPv6 without brackets)
  std::filesystem::path web_root;    // canonical
};

// Adds a name or address to policy.hosts, in lower case (how they are compared).
void add_host(HttpPolicy& policy, std::string_view name);

// The names (DNS) and addresses (IP) on a PEM certificate's subjectAltName, lower case.
std::vector<std::string> certificate_hosts(const std::string& cert_file);

// "name", "name:port", "[v6]:port" -> allowed when the name is one of policy.hosts (any port:
// the Host header is checked for the name; the socket has the port).
bool host_allowed(const HttpPolicy& policy, std::string_view host_header) noexcept;
// "scheme://name[:port]": our scheme, one of our names, our port (or the scheme's default when
// we serve on it).
bool origin_allowed(const HttpPolicy& policy, std::string_view origin) noexcept;

// The file under root that a request target names, or empty: resolved component by component
// (no "..", no empty or dot components, no backslash or NUL), then canonical, and refused
// unless it is still under root by path components (a symlink out of the root, or into a
// sibling whose name begins with the root's, is not served).
std::filesystem::path resolve_static(const std::filesystem::path& root, std::string_view target);

enum class RequestVerdict { kServe, kUpgrade, kBadHost, kForeignOrigin, kBadRequest };
// What to do with a request (an upgrade only when Host and Origin pass).
RequestVerdict check_request(const HttpPolicy& policy,
                             const boost::beast::http::request<boost::beast::http::string_body>& req);

// The response to a request the server does not upgrade: the file (GET/HEAD), 403, 404, 405, 400,
// always with the security headers (CSP, nosniff, Referrer-Policy, Permissions-Policy, COOP,
// CORP, HSTS on TLS).
boost::beast::http::response<boost::beast::http::string_body> make_response(
    const HttpPolicy& policy, const boost::beast::http::request<boost::beast::http::string_body>& req,
    RequestVerdict verdict);

}  // namespace proxbase::companion
