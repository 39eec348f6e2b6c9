#include "proxbase/pki/pki.hpp"

#include <openssl/bn.h>
#include <openssl/pem.h>
#include <openssl/rand.h>
#include <openssl/x509v3.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "proxbase/comms/openssl_handles.hpp"
#include "proxbase/comms/security.hpp"

namespace proxbase::pki {
namespace {

namespace fs = std::filesystem;
namespace ossl = comms::ossl;

constexpr const char* kOrganisation = "proxbase";
constexpr long kDay = 24 * 3600;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw PkiError(path + ": " + what);
}

std::string openssl_reason() {
  const std::string e = ossl::last_error();
  return e.empty() ? "OpenSSL error" : e;
}

ossl::Key new_key() {
  ossl::Key key(EVP_PKEY_Q_keygen(nullptr, nullptr, "EC", "P-256"));
  if (!key) throw PkiError("EC P-256 key generation failed: " + openssl_reason());
  return key;
}

void add_extension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (ext == nullptr) throw PkiError(std::string("certificate extension ") + value + ": " + openssl_reason());
  X509_add_ext(cert, ext, -1);
  X509_EXTENSION_free(ext);
}

// An empty v3 certificate with a random positive 128-bit serial, named CN=common_name,O=proxbase.
ossl::Cert new_certificate(const std::string& common_name) {
  ossl::Cert cert(X509_new());
  X509_set_version(cert.get(), 2);
  unsigned char serial[16];
  RAND_bytes(serial, sizeof serial);
  serial[0] &= 0x7f;  // positive
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(cert.get()));
  BN_free(bn);
  X509_NAME* name = X509_get_subject_name(cert.get());
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_UTF8,
                             reinterpret_cast<const unsigned char*>(kOrganisation), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8,
                             reinterpret_cast<const unsigned char*>(common_name.c_str()), -1, -1, 0);
  return cert;
}

// A v3 certificate for `key` named CN=common_name,O=proxbase, signed by issuer (self when null).
ossl::Cert make_certificate(EVP_PKEY* key, const std::string& common_name, X509* issuer,
                            EVP_PKEY* issuer_key, std::time_t not_before, long days, bool ca) {
  ossl::Cert cert = new_certificate(common_name);
  X509_NAME* name = X509_get_subject_name(cert.get());
  X509_set_issuer_name(cert.get(), issuer != nullptr ? X509_get_subject_name(issuer) : name);
  ASN1_TIME_set(X509_getm_notBefore(cert.get()), not_before);
  ASN1_TIME_set(X509_getm_notAfter(cert.get()), not_before + days * kDay);
  X509_set_pubkey(cert.get(), key);
  X509* signer = issuer != nullptr ? issuer : cert.get();
  add_extension(cert.get(), signer, NID_basic_constraints, ca ? "critical,CA:TRUE" : "critical,CA:FALSE");
  add_extension(cert.get(), signer, NID_key_usage,
                ca ? "critical,keyCertSign,cRLSign,digitalSignature" : "critical,digitalSignature,keyAgreement");
  add_extension(cert.get(), signer, NID_subject_key_identifier, "hash");
  if (X509_sign(cert.get(), issuer_key != nullptr ? issuer_key : key, EVP_sha256()) <= 0) {
    throw PkiError("signing the certificate of " + common_name + ": " + openssl_reason());
  }
  return cert;
}

void write_file(const fs::path& path, const std::string& text, mode_t mode = 0644) {
  // Written beside and renamed: a crash never leaves half a certificate under the real name.
  // Created with its mode (a key is never readable by others, not even between an open and a
  // chmod); a leftover .tmp of a crash is removed first, so O_EXCL never meets an old mode.
  const fs::path tmp = path.string() + ".tmp";
  ::unlink(tmp.c_str());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, mode);
  if (fd < 0) fail(path.string(), std::string("cannot write: ") + std::strerror(errno));
  // A public file (a certificate) gets its exact mode whatever the umask; a private one keeps
  // the creation's.
  if ((mode & 077) != 0) ::fchmod(fd, mode);
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok) fail(path.string(), "write failed");
  fs::rename(tmp, path);
}

std::string pem_of(X509* cert) {
  ossl::Bio bio(BIO_new(BIO_s_mem()));
  PEM_write_bio_X509(bio.get(), cert);
  return ossl::mem_text(bio.get());
}

std::string pem_of(X509_CRL* crl) {
  ossl::Bio bio(BIO_new(BIO_s_mem()));
  PEM_write_bio_X509_CRL(bio.get(), crl);
  return ossl::mem_text(bio.get());
}

std::string pem_of(EVP_PKEY* key) {
  ossl::Bio bio(BIO_new(BIO_s_mem()));
  PEM_write_bio_PrivateKey(bio.get(), key, nullptr, nullptr, 0, nullptr, nullptr);
  return ossl::mem_text(bio.get());
}

// S/MIME, detached, text/plain content: what `openssl smime -sign -text` writes.
std::string smime_sign(const std::string& document, X509* signer, EVP_PKEY* key) {
  constexpr int kFlags = PKCS7_TEXT | PKCS7_DETACHED;
  ossl::Bio in(BIO_new_mem_buf(document.data(), static_cast<int>(document.size())));
  ossl::Pkcs7 p7(PKCS7_sign(signer, key, nullptr, in.get(), kFlags));
  if (!p7) throw PkiError("S/MIME signing: " + openssl_reason());
  ossl::Bio again(BIO_new_mem_buf(document.data(), static_cast<int>(document.size())));
  ossl::Bio out(BIO_new(BIO_s_mem()));
  if (SMIME_write_PKCS7(out.get(), p7.get(), again.get(), kFlags) != 1) {
    throw PkiError("S/MIME writing: " + openssl_reason());
  }
  return ossl::mem_text(out.get());
}

std::string xml_time(std::time_t t) {
  struct tm tm {};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  return text;
}

std::string domains_xml(std::uint32_t lo, std::uint32_t hi, const char* indent) {
  std::ostringstream s;
  s << indent << "<domains><id_range><min>" << lo << "</min><max>" << hi
    << "</max></id_range></domains>\n";
  return s.str();
}

bool contains(std::span<const char* const> topics, std::string_view t) {
  return std::any_of(topics.begin(), topics.end(), [&](const char* x) { return t == x; });
}

std::string topics_xml(const char* element, const std::set<std::string>& topics) {
  if (topics.empty()) return "";
  std::string s = std::string("      <") + element + ">\n        <topics>\n";
  for (const auto& t : topics) s += "          <topic>" + t + "</topic>\n";
  return s + "        </topics>\n      </" + element + ">\n";
}

std::string permissions_xml(const std::string& grant, const std::string& subject,
                            const std::vector<std::string>& role_names, std::time_t not_before,
                            std::time_t not_after, std::uint32_t lo, std::uint32_t hi) {
  std::set<std::string> publish, subscribe;
  std::string joined;
  for (const auto& name : role_names) {
    const comms::Role* role = comms::find_role(name);
    for (const char* t : role->publish) publish.insert(t);
    for (const char* t : role->subscribe) subscribe.insert(t);
    joined += (joined.empty() ? "" : ",") + name;
  }
  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- proxbase permissions of '" << grant << "', roles: " << joined
    << " (proxbase security add). Anything not allowed here is denied. -->\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd\">\n"
    << "  <permissions>\n    <grant name=\"" << grant << "\">\n"
    << "      <subject_name>" << subject << "</subject_name>\n"
    << "      <validity><not_before>" << xml_time(not_before) << "</not_before><not_after>"
    << xml_time(not_after) << "</not_after></validity>\n"
    << "      <allow_rule>\n" << domains_xml(lo, hi, "        ")
    << topics_xml("publish", publish) << topics_xml("subscribe", subscribe)
    << "      </allow_rule>\n      <default>DENY</default>\n    </grant>\n  </permissions>\n</dds>\n";
  // The roles line rides inside the signed document: `show` reads it back from there.
  return s.str();
}

bool valid_name(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
  }) && name[0] != '.';
}

struct Authority {
  ossl::Cert cert;
  ossl::Key key;
};

Authority load_authority(const fs::path& dir, const char* which) {
  std::string err;
  Authority a;
  const std::string cert = (dir / (std::string(which) + ".pem")).string();
  const std::string key = (dir / "private" / (std::string(which) + ".key.pem")).string();
  a.cert = ossl::read_certificate(cert, &err);
  if (!a.cert) fail(cert, err + " (is " + dir.string() + " a PKI made by `proxbase security init`?)");
  a.key = ossl::read_private_key(key, &err);
  if (!a.key) fail(key, err);
  return a;
}

// The domain range the governance covers (written by init, read back for new grants).
std::pair<std::uint32_t, std::uint32_t> governance_domains(const fs::path& dir) {
  std::ifstream in(dir / "governance.xml");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  const auto number = [&](const char* tag, std::uint32_t fallback) -> std::uint32_t {
    const std::string open = std::string("<") + tag + ">";
    const auto at = xml.find(open);
    if (at == std::string::npos) return fallback;
    return static_cast<std::uint32_t>(std::stoul(xml.substr(at + open.size())));
  };
  return {number("min", 0), number("max", 230)};
}

std::vector<std::string> split_roles(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    part.erase(0, part.find_first_not_of(' '));
    part.erase(part.find_last_not_of(' ') + 1);
    if (!part.empty()) out.push_back(part);
  }
  return out;
}

std::vector<std::string> elements(const std::string& xml, const std::string& section) {
  std::vector<std::string> out;
  const auto begin = xml.find("<" + section + ">");
  const auto end = xml.find("</" + section + ">");
  if (begin == std::string::npos || end == std::string::npos) return out;
  const std::string body = xml.substr(begin, end - begin);
  for (std::size_t at = body.find("<topic>"); at != std::string::npos; at = body.find("<topic>", at + 1)) {
    const auto close = body.find("</topic>", at);
    out.push_back(body.substr(at + 7, close - at - 7));
  }
  return out;
}

std::string date_text(std::time_t t) {
  struct tm tm {};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d", &tm);
  return text;
}

std::string short_topic(const std::string& t) {
  const auto slash = t.find_last_of('/');
  return slash == std::string::npos ? t : t.substr(slash + 1);
}

}  // namespace

std::string governance_xml(std::uint32_t lo, std::uint32_t hi) {
  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- proxbase governance (proxbase security init): only participants authenticated by the\n"
    << "     identity CA and allowed by a permissions document signed by the permissions CA join;\n"
    << "     discovery and liveliness are encrypted, every RTPS message is signed; commands and\n"
    << "     state are signed, a person's data is encrypted. -->\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
    << "  <domain_access_rules>\n    <domain_rule>\n" << domains_xml(lo, hi, "      ")
    << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
    << "      <enable_join_access_control>true</enable_join_access_control>\n"
    << "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
    << "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
    << "      <rtps_protection_kind>SIGN</rtps_protection_kind>\n"
    << "      <topic_access_rules>\n";
  const auto rule = [&s](const std::string& expression, const char* data) {
    s << "        <topic_rule>\n"
      << "          <topic_expression>" << expression << "</topic_expression>\n"
      << "          <enable_discovery_protection>true</enable_discovery_protection>\n"
      << "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
      << "          <enable_read_access_control>true</enable_read_access_control>\n"
      << "          <enable_write_access_control>true</enable_write_access_control>\n"
      << "          <metadata_protection_kind>SIGN</metadata_protection_kind>\n"
      << "          <data_protection_kind>" << data << "</data_protection_kind>\n"
      << "        </topic_rule>\n";
  };
  for (const char* t : comms::all_topics()) {
    rule(t, contains(comms::encrypted_topics(), t) ? "ENCRYPT" : "NONE");
  }
  rule("*", "ENCRYPT");  // anything added later is controlled and private until classified
  s << "      </topic_access_rules>\n    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return s.str();
}

void make_tls_certificate(const std::string& cert_path, const std::string& key_path,
                          const std::vector<std::string>& dns_names,
                          const std::vector<std::string>& ip_addresses, long days) {
  if (dns_names.empty()) throw PkiError(cert_path + ": a TLS certificate needs at least one name");
  ossl::Key key = new_key();
  ossl::Cert cert = new_certificate(dns_names.front());
  X509_NAME* name = X509_get_subject_name(cert.get());
  X509_set_issuer_name(cert.get(), name);
  const std::time_t now = std::time(nullptr);
  ASN1_TIME_set(X509_getm_notBefore(cert.get()), now - 300);  // tolerate a tablet's clock skew
  ASN1_TIME_set(X509_getm_notAfter(cert.get()), now + days * kDay);
  X509_set_pubkey(cert.get(), key.get());
  std::string san;
  for (const auto& d : dns_names) san += (san.empty() ? "DNS:" : ",DNS:") + d;
  for (const auto& ip : ip_addresses) san += ",IP:" + ip;
  add_extension(cert.get(), cert.get(), NID_basic_constraints, "critical,CA:FALSE");
  add_extension(cert.get(), cert.get(), NID_key_usage, "critical,digitalSignature");
  add_extension(cert.get(), cert.get(), NID_ext_key_usage, "serverAuth");
  add_extension(cert.get(), cert.get(), NID_subject_alt_name, san.c_str());
  if (X509_sign(cert.get(), key.get(), EVP_sha256()) <= 0) {
    throw PkiError("signing the TLS certificate " + cert_path + ": " + openssl_reason());
  }
  write_file(key_path, pem_of(key.get()), 0600);
  write_file(cert_path, pem_of(cert.get()), 0644);
}

void init_pki(const std::string& dir_text, const InitOptions& o) {
  const fs::path dir(dir_text);
  if (fs::exists(dir) && !(fs::is_directory(dir) && fs::is_empty(dir))) {
    fail(dir_text, "exists and is not empty (a PKI is made once; add participants with "
                   "`proxbase security add`)");
  }
  if (o.domain_min > o.domain_max || o.domain_max > 230) fail(dir_text, "bad domain range");
  std::error_code ec;
  fs::create_directories(dir / "private", ec);
  if (ec) fail((dir / "private").string(), ec.message());
  fs::create_directories(dir / "identities", ec);
  ::chmod((dir / "private").c_str(), 0700);
  const std::time_t now = std::time(nullptr);
  for (const char* which : {"identity_ca", "permissions_ca"}) {
    ossl::Key key = new_key();
    const std::string cn = std::string("proxbase ") +
                           (std::string(which) == "identity_ca" ? "identity CA" : "permissions CA");
    ossl::Cert cert = make_certificate(key.get(), cn, nullptr, nullptr, now - 60, o.ca_days, true);
    write_file(dir / "private" / (std::string(which) + ".key.pem"), pem_of(key.get()), 0600);
    write_file(dir / (std::string(which) + ".pem"), pem_of(cert.get()));
  }
  const Authority perm = load_authority(dir, "permissions_ca");
  const std::string governance = governance_xml(o.domain_min, o.domain_max);
  write_file(dir / "governance.xml", governance);
  write_file(dir / "governance.p7s", smime_sign(governance, perm.cert.get(), perm.key.get()));
  if (o.default_identities) {
    for (const char* role : {"daemon", "companion", "tracker", "observer"}) {
      add_identity(dir_text, role, {role}, o.identity);
    }
  }
}

void add_identity(const std::string& dir_text, const std::string& name,
                  const std::vector<std::string>& role_names, const IdentityOptions& o) {
  const fs::path dir(dir_text);
  if (!valid_name(name)) {
    throw PkiError("participant name '" + name + "': use 1-64 letters, digits, '-', '_' or '.'");
  }
  if (role_names.empty()) throw PkiError("participant '" + name + "': give at least one --role");
  for (const auto& r : role_names) {
    if (comms::find_role(r) == nullptr) {
      std::string known;
      for (const auto& role : comms::roles()) known += (known.empty() ? "" : ", ") + std::string(role.name);
      throw PkiError("role '" + r + "': unknown (roles: " + known + ")");
    }
  }
  const Authority id_ca = load_authority(dir, "identity_ca");
  const Authority perm_ca = load_authority(dir, "permissions_ca");
  const std::time_t not_before = o.not_before != 0 ? o.not_before : std::time(nullptr) - 60;
  ossl::Key key = new_key();
  ossl::Cert cert = make_certificate(key.get(), name, id_ca.cert.get(), id_ca.key.get(),
                                     not_before, o.days, false);
  const auto [lo, hi] = governance_domains(dir);
  const std::string doc = permissions_xml(name, ossl::subject_text(cert.get()), role_names,
                                          not_before, not_before + o.days * kDay, lo, hi);
  const fs::path id = dir / "identities" / name;
  std::error_code ec;
  fs::create_directories(id, ec);
  if (ec) fail(id.string(), ec.message());
  write_file(id / "key.pem", pem_of(key.get()), 0600);
  write_file(id / "cert.pem", pem_of(cert.get()));
  write_file(id / "permissions.xml", doc);
  write_file(id / "permissions.p7s", smime_sign(doc, perm_ca.cert.get(), perm_ca.key.get()));
}

void revoke_identity(const std::string& dir_text, const std::string& name) {
  const fs::path dir(dir_text);
  const Authority id_ca = load_authority(dir, "identity_ca");
  const std::string cert_path = (dir / "identities" / name / "cert.pem").string();
  std::string err;
  const ossl::Cert cert = ossl::read_certificate(cert_path, &err);
  if (!cert) fail(cert_path, err + " (no participant '" + name + "' in " + dir_text + ")");
  const fs::path crl_path = dir / "identity_ca.crl";
  ossl::Crl crl(X509_CRL_new());
  X509_CRL_set_version(crl.get(), 1);  // v2
  X509_CRL_set_issuer_name(crl.get(), X509_get_subject_name(id_ca.cert.get()));
  if (fs::exists(crl_path)) {
    const ossl::Crl old = ossl::read_crl(crl_path.string(), &err);
    if (!old) fail(crl_path.string(), err);
    const STACK_OF(X509_REVOKED)* entries = X509_CRL_get_REVOKED(old.get());
    for (int i = 0; i < sk_X509_REVOKED_num(entries); ++i) {
      const X509_REVOKED* r = sk_X509_REVOKED_value(entries, i);
      if (ASN1_INTEGER_cmp(X509_REVOKED_get0_serialNumber(r), X509_get_serialNumber(cert.get())) == 0) {
        return;  // already revoked
      }
      X509_CRL_add0_revoked(crl.get(), X509_REVOKED_dup(r));
    }
  }
  const std::time_t now = std::time(nullptr);
  X509_REVOKED* entry = X509_REVOKED_new();
  X509_REVOKED_set_serialNumber(entry, X509_get_serialNumber(cert.get()));
  ASN1_TIME* when = ASN1_TIME_set(nullptr, now);
  X509_REVOKED_set_revocationDate(entry, when);
  X509_CRL_add0_revoked(crl.get(), entry);
  X509_CRL_set1_lastUpdate(crl.get(), when);
  // Valid as long as the CA: an expired list would make every handshake fail.
  X509_CRL_set1_nextUpdate(crl.get(), X509_get0_notAfter(id_ca.cert.get()));
  ASN1_TIME_free(when);
  X509_CRL_sort(crl.get());
  if (X509_CRL_sign(crl.get(), id_ca.key.get(), EVP_sha256()) <= 0) {
    fail(crl_path.string(), "signing: " + openssl_reason());
  }
  write_file(crl_path, pem_of(crl.get()));
}

PkiInfo inspect_pki(const std::string& dir_text) {
  const fs::path dir(dir_text);
  PkiInfo info;
  std::string err;
  const ossl::Cert id_ca = ossl::read_certificate((dir / "identity_ca.pem").string(), &err);
  if (!id_ca) fail((dir / "identity_ca.pem").string(), err);
  const ossl::Cert perm_ca = ossl::read_certificate((dir / "permissions_ca.pem").string(), &err);
  if (!perm_ca) fail((dir / "permissions_ca.pem").string(), err);
  info.identity_ca_subject = ossl::subject_text(id_ca.get());
  info.permissions_ca_subject = ossl::subject_text(perm_ca.get());
  info.identity_ca_not_after = ossl::to_time_t(X509_get0_notAfter(id_ca.get()));
  info.permissions_ca_not_after = ossl::to_time_t(X509_get0_notAfter(perm_ca.get()));
  if (!ossl::read_signed_document((dir / "governance.p7s").string(), perm_ca.get(), &err)) {
    info.governance_problem = err;
  }
  std::vector<fs::path> folders;
  if (fs::is_directory(dir / "identities")) {
    for (const auto& e : fs::directory_iterator(dir / "identities")) {
      if (e.is_directory()) folders.push_back(e.path());
    }
  }
  std::sort(folders.begin(), folders.end());
  for (const auto& folder : folders) {
    IdentityInfo id;
    id.name = folder.filename().string();
    id.problem = comms::check_security({true, dir_text, id.name});
    if (ossl::Cert cert = ossl::read_certificate((folder / "cert.pem").string(), &err)) {
      id.subject = ossl::subject_text(cert.get());
      id.not_after = ossl::to_time_t(X509_get0_notAfter(cert.get()));
    }
    // What the signed document grants (read from the signed content, not the .xml beside it).
    if (const auto doc = ossl::read_signed_document((folder / "permissions.p7s").string(),
                                                    perm_ca.get(), &err)) {
      const auto roles_at = doc->find("roles: ");
      if (roles_at != std::string::npos) {
        const auto end = doc->find(" (", roles_at);
        id.roles = split_roles(doc->substr(roles_at + 7, end - roles_at - 7));
      }
      id.publish = elements(*doc, "publish");
      id.subscribe = elements(*doc, "subscribe");
    }
    info.identities.push_back(std::move(id));
  }
  return info;
}

std::string format_pki(const PkiInfo& info) {
  std::ostringstream s;
  s << "identity CA     " << info.identity_ca_subject << ", expires "
    << date_text(info.identity_ca_not_after) << "\n"
    << "permissions CA  " << info.permissions_ca_subject << ", expires "
    << date_text(info.permissions_ca_not_after) << "\n"
    << "governance      "
    << (info.governance_problem.empty() ? "signed by the permissions CA; unauthenticated "
                                          "participants refused; discovery encrypted; "
                                          "person data encrypted, commands signed"
                                        : "INVALID: " + info.governance_problem)
    << "\n\n";
  const auto list = [](const std::vector<std::string>& topics) {
    std::string t;
    for (const auto& x : topics) t += (t.empty() ? "" : " ") + short_topic(x);
    return t.empty() ? std::string("-") : t;
  };
  s << std::left << std::setw(14) << "participant" << std::setw(20) << "roles" << std::setw(12)
    << "expires" << "may write / may read\n";
  for (const auto& id : info.identities) {
    std::string roles;
    for (const auto& r : id.roles) roles += (roles.empty() ? "" : ",") + r;
    s << std::setw(14) << id.name << std::setw(20) << roles << std::setw(12)
      << (id.not_after != 0 ? date_text(id.not_after) : "?") << "write: " << list(id.publish)
      << "\n" << std::setw(46) << "" << "read:  " << list(id.subscribe) << "\n";
    if (!id.problem.empty()) s << std::setw(46) << "" << "NOT USABLE: " << id.problem << "\n";
  }
  return s.str();
}

}  // namespace proxbase::pki
