// The companion's parts: pairing (one-time codes, tokens, restarts, a corrupt file), the TLS
// certificate, and the web server: static files with their headers over HTTP, a path outside the
// web root refused, WebSocket messages both ways, plain HTTP refused off loopback; and the
// reaction-time task's message against the real companion (companion_rig.hpp).
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>
#include <thread>

#include "companion_rig.hpp"
#include "proxbase/companion/companion.hpp"
#include "proxbase/companion/http_policy.hpp"
#include "proxbase/companion/messages.hpp"
#include "proxbase/companion/pairing.hpp"
#include "proxbase/companion/web_server.hpp"
#include "proxbase/personalize/preference_store.hpp"
#include "proxbase/personalize/reaction_time.hpp"

namespace fs = std::filesystem;
namespace pc = proxbase::companion;
namespace beast = boost::beast;
namespace http = beast::http;
namespace asio = boost::asio;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("proxbase_companion_" + std::to_string(getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Pairing, a_code_pairs_one_tablet_once_and_the_pairing_survives_a_restart) {
  const fs::path file = fresh_dir("pair") / "pairing.json";
  std::string token;
  {
    pc::PairingStore store(file);
    const std::string code = store.new_code();
    ASSERT_EQ(code.size(), 6u);
    const auto t = store.redeem(code, "kitchen tablet");
    ASSERT_TRUE(t);
    token = *t;
    EXPECT_FALSE(store.redeem(code, "another")) << "a code is good for one tablet only";
    EXPECT_FALSE(store.redeem("000000" == code ? "111111" : "000000", "guess"));
  }
  pc::PairingStore again(file);
  EXPECT_TRUE(again.is_paired(token));
  EXPECT_FALSE(again.is_paired(token + "0"));
  EXPECT_FALSE(again.is_paired(""));
  EXPECT_EQ(again.paired_devices(), std::vector<std::string>{"kitchen tablet"});
  struct stat st {};
  ASSERT_EQ(::stat(file.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u) << "the pairing file is the service's alone";
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text.find(token), std::string::npos) << "tokens are stored only as hashes";
  again.unpair_all();
  EXPECT_FALSE(pc::PairingStore(file).is_paired(token));
}

namespace {
// A six-digit code that is none of the pending ones.
std::string wrong_code(int k, const std::vector<std::string>& pending) {
  for (int v = k;; v += 7919) {
    char c[8];
    std::snprintf(c, sizeof c, "%06d", v % 1000000);
    if (std::find(pending.begin(), pending.end(), c) == pending.end()) return c;
  }
}
}  // namespace

TEST(Pairing, an_address_with_five_wrong_codes_may_try_no_more_but_the_owners_tablet_still_pairs) {
  const fs::path file = fresh_dir("guess") / "pairing.json";
  pc::PairingStore store(file);
  const std::string good = store.new_code();
  pc::PairingStore::Refusal why{};
  for (int k = 0; k < pc::PairingStore::kMaxWrongCodesPerAddress; ++k) {
    EXPECT_FALSE(store.redeem(wrong_code(k, {good}), "guess", "192.168.1.66", &why));
    EXPECT_EQ(why, pc::PairingStore::Refusal::kWrongCode);
  }
  // The stranger's address is done, even with the right code; the owner's tablet is not.
  EXPECT_FALSE(store.redeem(good, "guess", "192.168.1.66", &why));
  EXPECT_EQ(why, pc::PairingStore::Refusal::kAddressBlocked);
  EXPECT_TRUE(store.redeem(good, "kitchen tablet", "192.168.1.20", &why)) << "a stranger cannot lock the owner out";
  // A new code gives every address its tries again.
  const std::string fresh = store.new_code();
  EXPECT_TRUE(pc::PairingStore(file).redeem(fresh, "second", "192.168.1.66"));
}

TEST(Pairing, twenty_wrong_codes_in_all_void_every_pending_code_even_across_a_restart) {
  const fs::path file = fresh_dir("guess_all") / "pairing.json";
  std::string good;
  {
    pc::PairingStore store(file);
    good = store.new_code();
    for (int k = 0; k < pc::PairingStore::kMaxWrongCodes - 1; ++k) {
      const std::string from = "10.0.0." + std::to_string(k / pc::PairingStore::kMaxWrongCodesPerAddress);
      EXPECT_FALSE(store.redeem(wrong_code(k, {good}), "guess", from));
    }
  }
  pc::PairingStore again(file);  // a restart keeps the count
  EXPECT_FALSE(again.redeem("1", "guess", "10.0.9.9"));  // the twentieth in all
  EXPECT_FALSE(again.redeem(good, "tablet", "192.168.1.20")) << "after 20 wrong codes every pending code is void";
  const std::string fresh = again.new_code();
  EXPECT_TRUE(again.redeem(fresh, "tablet", "192.168.1.20")) << "a new code works";
  EXPECT_EQ(again.paired_devices().size(), 1u);
}

TEST(Pairing, a_device_is_unpaired_by_name_and_the_others_stay) {
  const fs::path file = fresh_dir("unpair") / "pairing.json";
  pc::PairingStore store(file);
  const auto a = store.redeem(store.new_code(), "kitchen");
  const auto b = store.redeem(store.new_code(), "lost phone");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(pc::PairingStore(file).unpair("lost phone"), 1);
  EXPECT_TRUE(store.is_paired(*a));
  EXPECT_FALSE(store.is_paired(*b));
  EXPECT_EQ(store.paired_token_hashes(), std::vector<std::string>{pc::PairingStore::token_hash(*a)});
}

TEST(Pairing, a_device_name_cut_inside_a_utf8_character_is_stored_whole_characters) {
  const fs::path file = fresh_dir("utf8") / "pairing.json";
  pc::PairingStore store(file);
  std::string name(255, 'a');
  name += "\xc3\xa9\xc3\xa9";  // a 2-byte character across the 256-byte cut
  ASSERT_TRUE(store.redeem(store.new_code(), name));
  const auto devices = pc::PairingStore(file).paired_devices();
  ASSERT_EQ(devices.size(), 1u);
  EXPECT_EQ(devices[0], std::string(255, 'a'));
}

TEST(Pairing, a_corrupt_pairing_file_is_refused_naming_it_not_replaced) {
  const fs::path file = fresh_dir("corrupt") / "pairing.json";
  std::ofstream(file) << "{ not json";
  try {
    pc::PairingStore store(file);
    FAIL() << "accepted a corrupt file";
  } catch (const pc::PairingError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  std::ifstream in(file);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(in)), {}), "{ not json");
}

TEST(TlsCertificate, is_made_once_with_the_hosts_names_and_a_private_key) {
  const fs::path dir = fresh_dir("tls");
  const auto [cert, key] = pc::ensure_tls_certificate(dir, {"192.168.1.20"});
  struct stat st {};
  ASSERT_EQ(::stat(key.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  FILE* f = std::fopen(cert.c_str(), "r");
  ASSERT_NE(f, nullptr);
  X509* x = PEM_read_X509(f, nullptr, nullptr, nullptr);
  std::fclose(f);
  ASSERT_NE(x, nullptr);
  EXPECT_EQ(X509_check_host(x, "localhost", 0, 0, nullptr), 1);
  EXPECT_EQ(X509_check_ip_asc(x, "192.168.1.20", 0), 1);
  EXPECT_EQ(X509_check_ip_asc(x, "127.0.0.1", 0), 1);
  X509_free(x);
  const auto again = pc::ensure_tls_certificate(dir, {});
  EXPECT_EQ(fs::last_write_time(again.first), fs::last_write_time(cert)) << "kept, not remade";
}

TEST(TlsCertificate, serving_on_every_interface_covers_every_address_and_the_mdns_name) {
  const fs::path dir = fresh_dir("tls_any");
  const auto [cert, key] = pc::ensure_tls_certificate(dir, {"0.0.0.0"});
  FILE* f = std::fopen(cert.c_str(), "r");
  ASSERT_NE(f, nullptr);
  X509* x = PEM_read_X509(f, nullptr, nullptr, nullptr);
  std::fclose(f);
  ASSERT_NE(x, nullptr);
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  EXPECT_EQ(X509_check_host(x, (std::string(host) + ".local").c_str(), 0, 0, nullptr), 1);
  for (const auto& ip : pc::host_ipv4_addresses()) EXPECT_EQ(X509_check_ip_asc(x, ip.c_str(), 0), 1) << ip;
  EXPECT_EQ(X509_check_ip_asc(x, "0.0.0.0", 0), 0) << "not a host address";
  X509_free(x);
}

TEST(QrCode, draws_an_svg) {
  const std::string svg = pc::qr_svg("https://robot.local:8443/#pair=123456");
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("<path"), std::string::npos);
}

TEST(WebServer, plain_http_is_refused_off_loopback) {
  pc::WebServerOptions o;
  o.address = "0.0.0.0";
  o.tls = false;
  o.port = 0;
  o.web_root = PROXBASE_COMPANION_WEB_ROOT;
  EXPECT_THROW(pc::WebServer(o, {}), pc::WebServerError);
}

TEST(WebServer, serves_the_app_and_carries_websocket_messages_both_ways) {
  pc::WebServerOptions o;
  o.address = "127.0.0.1";
  o.tls = false;
  o.port = 0;
  o.web_root = PROXBASE_COMPANION_WEB_ROOT;
  std::promise<std::string> got;
  pc::WebServer* server_ptr = nullptr;
  pc::WebServer server(o, {[](pc::ClientId, const pc::ClientInfo&) {},
                           [&](pc::ClientId c, std::string_view t, bool) {
                             got.set_value(std::string(t));
                             server_ptr->send(c, "{\"type\":\"echo\"}");
                           },
                           [](pc::ClientId) {}, {}});
  server_ptr = &server;
  asio::io_context io;
  asio::ip::tcp::resolver resolver(io);
  const auto endpoints = resolver.resolve("127.0.0.1", std::to_string(server.port()));
  {
    beast::tcp_stream stream(io);
    stream.connect(endpoints);
    http::request<http::empty_body> req{http::verb::get, "/", 11};
    req.set(http::field::host, "127.0.0.1");
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response<http::string_body> res;
    http::read(stream, buffer, res);
    EXPECT_EQ(res.result(), http::status::ok);
    EXPECT_NE(res.body().find("STOP"), std::string::npos);
    EXPECT_NE(std::string(res["Content-Security-Policy"]).find("default-src 'self'"), std::string::npos);
    http::request<http::empty_body> bad{http::verb::get, "/../../etc/passwd", 11};
    bad.set(http::field::host, "127.0.0.1");
    http::write(stream, bad);
    http::response<http::string_body> res2;
    http::read(stream, buffer, res2);
    EXPECT_EQ(res2.result(), http::status::not_found);
  }
  beast::websocket::stream<beast::tcp_stream> ws(io);
  beast::get_lowest_layer(ws).connect(endpoints);
  ws.handshake("127.0.0.1", "/ws");
  ws.write(asio::buffer(std::string("{\"type\":\"ping\"}")));
  auto fut = got.get_future();
  ASSERT_EQ(fut.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  EXPECT_EQ(fut.get(), "{\"type\":\"ping\"}");
  beast::flat_buffer in;
  ws.read(in);
  EXPECT_EQ(beast::buffers_to_string(in.data()), "{\"type\":\"echo\"}");
  ws.close(beast::websocket::close_code::normal);
}

namespace {
// An HTTPS server on loopback with the certificate made at first start in a fresh `name` folder.
pc::WebServerOptions https_options(const std::string& name, std::string* cert_file = nullptr) {
  const auto [cert, key] = pc::ensure_tls_certificate(fresh_dir(name), {});
  pc::WebServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  o.cert_file = cert;
  o.key_file = key;
  o.web_root = PROXBASE_COMPANION_WEB_ROOT;
  if (cert_file) *cert_file = cert;
  return o;
}
}  // namespace

TEST(WebServer, serves_https_with_the_certificate_made_at_first_start) {
  std::string cert;
  pc::WebServer server(https_options("https", &cert), {});
  asio::io_context io;
  asio::ssl::context ctx(asio::ssl::context::tls_client);
  ctx.load_verify_file(cert);  // the tablet, once it has accepted the robot's certificate
  ctx.set_verify_mode(asio::ssl::verify_peer);
  beast::ssl_stream<beast::tcp_stream> stream(io, ctx);
  asio::ip::tcp::resolver resolver(io);
  beast::get_lowest_layer(stream).connect(resolver.resolve("127.0.0.1", std::to_string(server.port())));
  stream.handshake(asio::ssl::stream_base::client);
  http::request<http::empty_body> req{http::verb::get, "/app.css", 11};
  req.set(http::field::host, "localhost");
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  EXPECT_EQ(res.result(), http::status::ok);
  EXPECT_EQ(std::string(res[http::field::content_type]), "text/css; charset=utf-8");
  EXPECT_FALSE(std::string(res["Strict-Transport-Security"]).empty());
}

TEST(Messages, every_message_of_the_app_passes_with_its_defaults_filled_in) {
  const std::vector<std::string> good = {
      R"({"type":"stop","anything":[1,{"x":null}]})",
      R"({"type":"ping"})",
      R"({"type":"hello","token":""})",
      R"x({"type":"pair","code":"123456","device":"Mozilla/5.0 (Linux; Android 14)"})x",
      R"({"type":"reset"})",
      R"({"type":"add_person","name":"Zoë Ångström"})",
      R"({"type":"start_session","person":"ada","condition":"virtual","trials":6,"sampler":"atl","token":"ab12"})",
      R"({"type":"cancel_session"})",
      R"({"type":"answer","prompt_id":1073741825,"trial_id":3,"choice":1})",
      R"({"type":"sus","person":"ada","answers":[1,2,3,4,5,5,4,3,2,1]})",
      R"({"type":"comfort","person":"ada"})",
      R"({"type":"personalize","person":"ada_2-b"})",
      R"({"type":"ack_notice"})",
      R"({"type":"reaction_test","person":"ada","taps_s":[0.42,-1.5,3,0.5,0.47,0.61]})",
  };
  for (const auto& text : good) {
    const auto r = pc::parse_message(text);
    EXPECT_TRUE(r.message) << text << ": " << r.error;
  }
  const auto s = pc::parse_message(R"({"type":"start_session","person":"ada"})");
  ASSERT_TRUE(s.message);
  EXPECT_EQ(s.message->body.at("condition"), "physical");
  EXPECT_EQ(s.message->body.at("sampler"), "rs");
  EXPECT_EQ(s.message->body.at("trials"), 6);
  EXPECT_EQ(s.message->body.at("token"), "");
}

TEST(Messages, a_wrong_type_length_enum_or_id_is_an_error_naming_the_field) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"type":"pair","code":123456})", "code"},
      {R"({"type":"hello","token":1})", "token"},
      {R"({"type":"pair","device":null})", "code"},  // null is absent: the code is missing
      {R"({"type":"start_session","person":"../etc","condition":"physical"})", "person"},
      {R"({"type":"start_session","person":"ada","condition":"teleport"})", "condition"},
      {R"({"type":"start_session","person":"ada","trials":0})", "trials"},
      {R"({"type":"answer","prompt_id":1,"trial_id":1,"choice":2})", "choice"},
      {R"({"type":"answer","prompt_id":18446744073709551615,"trial_id":1,"choice":0})", "prompt_id"},
      {R"({"type":"sus","person":"ada","answers":[1,2,3,4,5,5,4,3,2,"1"]})", "answers"},
      {R"({"type":"add_person","name":"a\u0007b"})", "name"},
      {R"({"type":"add_person","name":"ok","admin":true})", "admin"},
      {R"({"type":["stop"]})", "type"},
      {R"({"type":"reaction_test","person":"ada","taps_s":[0.4,"0.5"]})", "taps_s"},
  };
  for (const auto& [text, field] : bad) {
    const auto r = pc::parse_message(text);
    EXPECT_FALSE(r.message) << text;
    EXPECT_NE(r.error.find(field), std::string::npos) << text << ": " << r.error;
  }
}

TEST(Messages, lengths_are_counted_in_code_points_not_bytes) {
  std::string name;
  for (int i = 0; i < 31; ++i) name += "\xc3\xa9";  // 31 characters, 62 bytes
  EXPECT_TRUE(pc::parse_message(nlohmann::json{{"type", "add_person"}, {"name", name}}.dump()).message);
  name += "\xc3\xa9";
  EXPECT_FALSE(pc::parse_message(nlohmann::json{{"type", "add_person"}, {"name", name}}.dump()).message);
  EXPECT_EQ(pc::utf8_code_points("a\xc3\xa9\xf0\x9f\x98\x81"), 3u);
}

TEST(Messages, a_reaction_tests_taps_are_one_to_ten_finite_numbers_in_range) {
  const auto parse = [](const std::string& taps) {
    return pc::parse_message(R"({"type":"reaction_test","person":"ada","taps_s":)" + taps + "}");
  };
  for (const std::string ok : {"[0.5]", "[1,2,3,4,5,6,7,8,9,10]", "[-60,3600,0]", "[0.123456789]"}) {
    const auto r = parse(ok);
    EXPECT_TRUE(r.message) << ok << ": " << r.error;
  }
  for (const std::string bad : {"[]", "[1,2,3,4,5,6,7,8,9,10,11]", R"(["0.5"])", R"([{"t":0.5}])", "[[0.5]]",
                                "[null]", "[true]", "0.5", R"("0.5")", "[3600.5]", "[-61]",
                                "[18446744073709551615]"}) {
    const auto r = parse(bad);
    EXPECT_FALSE(r.message) << bad;
    EXPECT_NE(r.error.find("taps_s"), std::string::npos) << bad << ": " << r.error;
  }
  // A number beyond a double is not JSON to the parser: no infinity reaches the check (which
  // would refuse it too). JSON has no NaN.
  for (const std::string inf : {"[1e400]", "[-1e400]", "[NaN]"}) EXPECT_FALSE(parse(inf).message) << inf;
  const auto missing = pc::parse_message(R"({"type":"reaction_test","person":"ada"})");
  EXPECT_FALSE(missing.message);
  EXPECT_NE(missing.error.find("taps_s is missing"), std::string::npos) << missing.error;
  const auto extra = pc::parse_message(R"({"type":"reaction_test","person":"ada","taps_s":[0.5],"kept":[true]})");
  EXPECT_FALSE(extra.message);
  EXPECT_NE(extra.error.find("kept"), std::string::npos) << extra.error;
  const auto who = pc::parse_message(R"({"type":"reaction_test","person":"../ada","taps_s":[0.5]})");
  EXPECT_FALSE(who.message);
  EXPECT_NE(who.error.find("person"), std::string::npos) << who.error;
}

// Found by companion_message_fuzz: an unknown type's name in the error was cut in bytes, inside a
// UTF-8 character, and the error reply could not be sent.
TEST(Messages, an_unknown_type_is_cut_before_a_code_point_in_the_error) {
  const auto r = pc::parse_message("{\"type\":\"" + std::string(31, 'a') + "\xc3\xa9\"}");
  ASSERT_FALSE(r.message);
  EXPECT_NO_THROW((void)nlohmann::json(r.error).dump());
}

TEST(WebServer, a_symlink_out_of_the_root_or_into_a_sibling_folder_is_not_served) {
  const fs::path d = fresh_dir("root_escape");
  fs::create_directories(d / "web");
  fs::create_directories(d / "web-private");
  std::ofstream(d / "web" / "index.html") << "<p>STOP</p>";
  std::ofstream(d / "web-private" / "secret.txt") << "secret";
  fs::create_symlink(d / "web-private" / "secret.txt", d / "web" / "secret.txt");
  fs::create_symlink(d / "web-private", d / "web" / "more");
  const fs::path root = fs::canonical(d / "web");
  EXPECT_EQ(pc::resolve_static(root, "/"), root / "index.html");
  EXPECT_TRUE(pc::resolve_static(root, "/secret.txt").empty());
  EXPECT_TRUE(pc::resolve_static(root, "/more/secret.txt").empty());
  EXPECT_TRUE(pc::resolve_static(root, "/../web-private/secret.txt").empty());
  EXPECT_TRUE(pc::resolve_static(root, "//index.html").empty());
  EXPECT_TRUE(pc::resolve_static(root, "/%2e%2e/web-private/secret.txt").empty());
}

namespace {
// A TLS handshake with the server offering only `ciphers` (TLS 1.2) or only TLS 1.3.
bool tls_handshake(unsigned short port, const char* tls12_ciphers, bool tls13) {
  asio::io_context io;
  asio::ssl::context ctx(asio::ssl::context::tls_client);
  ctx.set_verify_mode(asio::ssl::verify_none);
  if (tls13) {
    SSL_CTX_set_min_proto_version(ctx.native_handle(), TLS1_3_VERSION);
  } else {
    SSL_CTX_set_max_proto_version(ctx.native_handle(), TLS1_2_VERSION);
    SSL_CTX_set_cipher_list(ctx.native_handle(), tls12_ciphers);
  }
  beast::ssl_stream<beast::tcp_stream> stream(io, ctx);
  beast::get_lowest_layer(stream).connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  beast::error_code ec;
  stream.handshake(asio::ssl::stream_base::client, ec);
  return !ec;
}
}  // namespace

TEST(WebServer, tls_is_1_2_with_aead_suites_or_1_3_and_cbc_is_refused) {
  pc::WebServer server(https_options("tls_suites"), {});
  EXPECT_TRUE(tls_handshake(server.port(), "ECDHE-RSA-AES128-GCM-SHA256:ECDHE-ECDSA-AES128-GCM-SHA256", false));
  EXPECT_TRUE(tls_handshake(server.port(), "ECDHE-RSA-CHACHA20-POLY1305:ECDHE-ECDSA-CHACHA20-POLY1305", false));
  EXPECT_TRUE(tls_handshake(server.port(), nullptr, true));
  EXPECT_FALSE(tls_handshake(server.port(), "ECDHE-RSA-AES128-SHA:ECDHE-ECDSA-AES128-SHA:AES128-SHA256:AES256-SHA", false))
      << "a CBC suite was accepted";
  EXPECT_FALSE(tls_handshake(server.port(), "AES128-GCM-SHA256:AES256-GCM-SHA384", false))
      << "RSA key exchange (no forward secrecy) was accepted";
  // The names on the certificate are the Host and Origin the server answers to.
  const auto& hosts = server.hosts();
  EXPECT_NE(std::find(hosts.begin(), hosts.end(), "localhost"), hosts.end());
  EXPECT_NE(std::find(hosts.begin(), hosts.end(), "127.0.0.1"), hosts.end());
}

namespace {

namespace pct = proxbase::companion::testing;
namespace pp = proxbase::personalize;
using json = nlohmann::json;
using namespace std::chrono_literals;

std::vector<pp::ReactionTestRecord> reaction_tests_of(const fs::path& store, const std::string& person) {
  pp::PreferenceStore s(store);
  const auto who = s.find_person(person);
  if (!who) return {};
  return s.reaction_tests_for_person(who->id);
}

// A paired tablet with one person, Ada ("ada"), added from it; the people list it was sent.
std::unique_ptr<pct::RawClient> tablet_with_ada(pct::CompanionRig& rig, json* people = nullptr) {
  auto tablet = rig.paired_client("kitchen tablet");
  tablet->send({{"type", "add_person"}, {"name", "Ada"}});
  const auto list = tablet->wait_for("people");
  if (!list || (*list)["added"] != "ada") throw std::runtime_error("Ada was not added");
  if (people) *people = (*list)["people"];
  return tablet;
}

}  // namespace

TEST(CompanionReactionTest, a_reaction_test_from_a_paired_tablet_is_stored_and_answered_tap_by_tap) {
  pct::CompanionRig rig;
  json people_before;
  auto tablet = tablet_with_ada(rig, &people_before);
  ASSERT_EQ(people_before.size(), 1u);
  EXPECT_TRUE(people_before[0]["reaction_time_s"].is_null()) << "not measured yet: " << people_before.dump();

  // One too early (negative), one lapse, four plausible: the median of the four.
  const std::vector<double> taps = {0.42, 0.5, -1.2, 0.47, 2.6, 0.55};
  tablet->send({{"type", "reaction_test"}, {"person", "ada"}, {"taps_s", taps}});
  const auto r = tablet->wait_for("reaction_recorded", 5000ms);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["person"], "ada");
  EXPECT_TRUE((*r)["valid"].get<bool>()) << r->dump();
  EXPECT_NEAR((*r)["reaction_time_s"].get<double>(), 0.485, 1e-9);
  EXPECT_EQ((*r)["taps_s"].get<std::vector<double>>(), taps);
  EXPECT_EQ((*r)["kept"].get<std::vector<bool>>(), (std::vector<bool>{true, true, false, true, false, true}));
  EXPECT_EQ((*r)["why"].get<std::vector<std::string>>(),
            (std::vector<std::string>{"counted", "counted", "too_early", "counted", "too_late", "counted"}));
  const auto people = tablet->wait_for("people");
  ASSERT_TRUE(people) << "the people list is sent again with the new reaction time";
  EXPECT_NEAR((*people)["people"][0]["reaction_time_s"].get<double>(), 0.485, 1e-9);

  auto stored = reaction_tests_of(rig.store_file(), "ada");
  ASSERT_EQ(stored.size(), 1u);
  EXPECT_EQ(stored[0].taps_s, taps);
  EXPECT_EQ(stored[0].kept, (std::vector<bool>{true, true, false, true, false, true}));
  EXPECT_NEAR(stored[0].reaction_time_s, 0.485, 1e-9);

  // Two anticipations and a lapse: not valid, nothing stored, the person asked to try again.
  tablet->send({{"type", "reaction_test"}, {"person", "ada"}, {"taps_s", {0.05, 3.0, 0.1}}});
  const auto bad = tablet->wait_for("reaction_recorded", 5000ms);
  ASSERT_TRUE(bad);
  EXPECT_FALSE((*bad)["valid"].get<bool>());
  EXPECT_TRUE((*bad)["reaction_time_s"].is_null());
  EXPECT_EQ((*bad)["kept"].get<std::vector<bool>>(), (std::vector<bool>{false, false, false}));
  EXPECT_EQ((*bad)["why"].get<std::vector<std::string>>(),
            (std::vector<std::string>{"too_early", "too_late", "too_early"}));
  EXPECT_NE((*bad)["message"].get<std::string>().find("try again"), std::string::npos) << bad->dump();
  EXPECT_EQ(reaction_tests_of(rig.store_file(), "ada").size(), 1u) << "an invalid test was stored";

  // A second valid test: the latest is the person's reaction time, in the welcome's list too.
  tablet->send({{"type", "reaction_test"}, {"person", "ada"}, {"taps_s", {0.61, 0.66, 0.58, 0.63, 0.6}}});
  const auto again = tablet->wait_for("reaction_recorded", 5000ms);
  ASSERT_TRUE(again);
  EXPECT_NEAR((*again)["reaction_time_s"].get<double>(), 0.61, 1e-9);
  EXPECT_EQ(reaction_tests_of(rig.store_file(), "ada").size(), 2u);
  std::string token;
  auto later = rig.paired_client("third tablet", &token);
  later->send({{"type", "hello"}, {"token", token}});
  const auto w = later->wait_for("welcome");
  ASSERT_TRUE(w);
  ASSERT_EQ((*w)["people"].size(), 1u);
  EXPECT_NEAR((*w)["people"][0]["reaction_time_s"].get<double>(), 0.61, 1e-9);
  EXPECT_EQ((*w)["reaction_time_prior_s"].get<double>(), pp::kReactionTimePriorS);
  EXPECT_EQ((*w)["reaction_taps"].get<int>(), pp::kReactionTaps);

  // A person who does not exist: refused, nothing stored.
  tablet->send({{"type", "reaction_test"}, {"person", "nobody"}, {"taps_s", {0.5, 0.5, 0.5}}});
  const auto unknown = tablet->wait_for("error", 5000ms);
  ASSERT_TRUE(unknown);
  EXPECT_NE((*unknown)["message"].get<std::string>().find("unknown person"), std::string::npos) << unknown->dump();
  EXPECT_TRUE(reaction_tests_of(rig.store_file(), "nobody").empty());
}

TEST(CompanionReactionTest, a_strangers_or_a_malformed_reaction_test_is_refused_naming_the_field_and_stores_nothing) {
  pct::CompanionRig rig;
  auto tablet = tablet_with_ada(rig);
  const json good = {{"type", "reaction_test"}, {"person", "ada"}, {"taps_s", {0.5, 0.52, 0.48}}};

  // An unpaired browser: refused, and told nothing of the fields.
  auto stranger = rig.client(pct::at("127.0.0.66"));
  for (const json& m : {good, json{{"type", "reaction_test"}, {"person", "ada"}, {"taps_s", "x"}}}) {
    stranger->send(m);
    const auto e = stranger->wait_for("error", 3000ms);
    ASSERT_TRUE(e) << m.dump();
    EXPECT_NE((*e)["message"].get<std::string>().find("only a paired tablet"), std::string::npos) << e->dump();
  }
  EXPECT_FALSE(stranger->wait_for("reaction_recorded", 300ms));

  // The paired tablet's malformed ones: an error naming the field.
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"type":"reaction_test","person":"ada","taps_s":["0.5","0.5","0.5"]})", "taps_s"},
      {R"({"type":"reaction_test","person":"ada","taps_s":[{"t":0.5},0.5,0.5]})", "taps_s"},
      {R"({"type":"reaction_test","person":"ada","taps_s":[0.5,0.5,0.5,0.5,0.5,0.5,0.5,0.5,0.5,0.5,0.5]})", "taps_s"},
      {R"({"type":"reaction_test","person":"ada","taps_s":[]})", "taps_s"},
      {R"({"type":"reaction_test","person":"ada","taps_s":0.5})", "taps_s"},
      {R"({"type":"reaction_test","person":"ada"})", "taps_s"},
      {R"({"type":"reaction_test","taps_s":[0.5,0.5,0.5]})", "person"},
      {R"({"type":"reaction_test","person":"ada","taps_s":[0.5,0.5,0.5],"reaction_time_s":0.5})",
       "unknown field 'reaction_time_s'"},
  };
  for (const auto& [text, field] : bad) {
    ASSERT_TRUE(tablet->send_text(text)) << text;
    const auto e = tablet->wait_for("error", 3000ms);
    ASSERT_TRUE(e) << "no error for " << text;
    const auto message = (*e)["message"].get<std::string>();
    EXPECT_NE(message.find("reaction_test: " + field), std::string::npos) << text << ": " << message;
    std::this_thread::sleep_for(30ms);  // within the per-connection budget
  }
  EXPECT_FALSE(tablet->wait_for("reaction_recorded", 300ms));
  EXPECT_TRUE(reaction_tests_of(rig.store_file(), "ada").empty()) << "a refused reaction test was stored";

  // The tablet is still the person's: a good one is stored, and the Stop still lands.
  tablet->send(good);
  const auto r = tablet->wait_for("reaction_recorded", 5000ms);
  ASSERT_TRUE(r);
  EXPECT_TRUE((*r)["valid"].get<bool>());
  EXPECT_EQ(reaction_tests_of(rig.store_file(), "ada").size(), 1u);
  const auto t = rig.stop_from(*tablet);
  EXPECT_TRUE(t.acked);
  EXPECT_TRUE(t.landed);
}
