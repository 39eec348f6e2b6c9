#include "proxbase/comms/security.hpp"

#include <openssl/x509_vfy.h>

#include <array>
#include <cstdlib>
#include <ctime>
#include <filesystem>

#include "proxbase/comms/openssl_handles.hpp"
#include "proxbase/comms/types.hpp"

#ifndef PROXBASE_DDS_SECURITY_LIB_DIR
#define PROXBASE_DDS_SECURITY_LIB_DIR "/usr/lib/x86_64-linux-gnu/libddsc0debian"
#endif

namespace proxbase::comms {
namespace {

namespace t = topic;

// clang-format off
constexpr std::array<const char*, 10> kAllTopics = {
  t::kStop, t::kReset, t::kApproachCommand, t::kPersonPose, t::kRoom, t::kSessionAnswer,
  t::kBaseState, t::kStopEvent, t::kComfortRadius, t::kSessionPrompt};
// Where a person is, how their home is laid out, whom the robot approaches, when they stopped it,
// what they answered and how close they like it: encrypted. Stop, Reset (the latency-critical
// path, no personal data) and the base's state: signed.
constexpr std::array<const char*, 7> kEncrypted = {
  t::kPersonPose, t::kRoom, t::kApproachCommand, t::kSessionAnswer, t::kStopEvent,
  t::kComfortRadius, t::kSessionPrompt};

constexpr std::array<const char*, 4> kDaemonWrites = {t::kBaseState, t::kStopEvent, t::kComfortRadius, t::kSessionPrompt};
constexpr std::array<const char*, 6> kDaemonReads = {t::kStop, t::kReset, t::kApproachCommand, t::kPersonPose, t::kRoom, t::kSessionAnswer};
// The companion runs the preference session (the session tool today, the tablet bridge later):
// it asks the questions (SessionPrompt) and relays the person's answers.
constexpr std::array<const char*, 5> kCompanionWrites = {t::kStop, t::kReset, t::kApproachCommand, t::kSessionAnswer, t::kSessionPrompt};
constexpr std::array<const char*, 7> kCompanionReads = {t::kBaseState, t::kComfortRadius, t::kStopEvent, t::kSessionPrompt, t::kSessionAnswer, t::kPersonPose, t::kRoom};
constexpr std::array<const char*, 2> kTrackerWrites = {t::kPersonPose, t::kRoom};
constexpr std::array<const char*, 2> kObserverReads = {t::kComfortRadius, t::kBaseState};
// The HIL rig's simulated world (never on a robot): it follows the trials to play the person.
constexpr std::array<const char*, 3> kSimulatorReads = {t::kApproachCommand, t::kStopEvent, t::kBaseState};

constexpr std::array<Role, 5> kRoles = {{
  {"daemon", "the robot daemon: drives the base; publishes its state, stop events and the comfort radius", kDaemonWrites, kDaemonReads},
  {"companion", "the person's side: Stop, Reset, approach commands and the session's questions and answers", kCompanionWrites, kCompanionReads},
  {"tracker", "the person tracker: where people are and the room, nothing else", kTrackerWrites, {}},
  {"observer", "read-only consumers (navigation, `proxbase radius`): comfort radius and base state", {}, kObserverReads},
  {"simulator", "the HIL rig's simulated world only (never on a robot): follows the approach commands to play the person", {}, kSimulatorReads},
}};
// clang-format on

std::string file_error(const std::string& path, const std::string& what) {
  return "dds.security: " + path + ": " + what;
}

// Text between <tag> and </tag> ("" when absent).
std::string element(const std::string& xml, const std::string& tag) {
  const std::string open = "<" + tag + ">";
  const auto begin = xml.find(open);
  if (begin == std::string::npos) return "";
  const auto end = xml.find("</" + tag + ">", begin);
  if (end == std::string::npos) return "";
  return xml.substr(begin + open.size(), end - begin - open.size());
}

// "2026-12-16T18:00:00" (UTC) -> seconds; -1 when malformed.
std::time_t parse_xml_time(const std::string& text) {
  struct tm tm {};
  const char* end = strptime(text.c_str(), "%Y-%m-%dT%H:%M:%S", &tm);
  if (end == nullptr) return -1;
  return timegm(&tm);
}

// A certificate within its validity, else the reason.
std::string validity_error(const X509* cert) {
  if (X509_cmp_current_time(X509_get0_notBefore(cert)) > 0) {
    return "certificate not valid before " + ossl::time_text(X509_get0_notBefore(cert));
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert)) < 0) {
    return "certificate expired on " + ossl::time_text(X509_get0_notAfter(cert));
  }
  return "";
}

std::string chain_error(X509* cert, X509* ca) {
  ossl::Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  ossl::StoreCtx ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), store.get(), cert, nullptr);
  if (X509_verify_cert(ctx.get()) == 1) return "";
  return X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get()));
}

}  // namespace

SecurityFiles security_files(std::string_view pki_dir, std::string_view identity) {
  const std::filesystem::path dir(pki_dir);
  const std::filesystem::path id = dir / "identities" / identity;
  const std::filesystem::path crl = dir / "identity_ca.crl";
  return {(dir / "identity_ca.pem").string(),  (dir / "permissions_ca.pem").string(),
          (dir / "governance.p7s").string(),   (id / "cert.pem").string(),
          (id / "key.pem").string(),           (id / "permissions.p7s").string(),
          std::filesystem::exists(crl) ? crl.string() : std::string()};
}

std::string check_security(const SecuritySettings& s) {
  if (!s.enabled) return "";
  if (s.pki_dir.empty()) return "dds.security.pki: empty (set a PKI folder or dds.security: off)";
  if (s.identity.empty()) return "dds.security.identity: empty";
  if (!std::filesystem::is_directory(s.pki_dir)) {
    return "dds.security.pki: " + s.pki_dir +
           ": no such folder (make one with `proxbase security init " + s.pki_dir +
           "`, or run without security with dds.security: off)";
  }
  const SecurityFiles f = security_files(s.pki_dir, s.identity);
  if (!std::filesystem::is_directory(std::filesystem::path(f.identity_certificate).parent_path())) {
    return "dds.security.identity: '" + s.identity + "' is not a participant of " + s.pki_dir +
           " (add it with `proxbase security add " + s.identity + " --role ROLE`)";
  }
  std::string err;
  const ossl::Cert id_ca = ossl::read_certificate(f.identity_ca, &err);
  if (!id_ca) return file_error(f.identity_ca, err);
  if (err = validity_error(id_ca.get()); !err.empty()) return file_error(f.identity_ca, err);
  const ossl::Cert perm_ca = ossl::read_certificate(f.permissions_ca, &err);
  if (!perm_ca) return file_error(f.permissions_ca, err);
  if (err = validity_error(perm_ca.get()); !err.empty()) return file_error(f.permissions_ca, err);

  const ossl::Cert cert = ossl::read_certificate(f.identity_certificate, &err);
  if (!cert) return file_error(f.identity_certificate, err);
  if (err = validity_error(cert.get()); !err.empty()) return file_error(f.identity_certificate, err);
  if (err = chain_error(cert.get(), id_ca.get()); !err.empty()) {
    return file_error(f.identity_certificate, "not issued by the identity CA " + f.identity_ca +
                                                  " (" + err + ")");
  }
  if (!f.crl.empty()) {
    const ossl::Crl crl = ossl::read_crl(f.crl, &err);
    if (!crl) return file_error(f.crl, err);
    if (X509_CRL_verify(crl.get(), X509_get0_pubkey(id_ca.get())) != 1) {
      ossl::last_error();
      return file_error(f.crl, "not signed by the identity CA " + f.identity_ca);
    }
    X509_REVOKED* revoked = nullptr;
    if (X509_CRL_get0_by_serial(crl.get(), &revoked, X509_get_serialNumber(cert.get())) == 1) {
      return file_error(f.identity_certificate,
                        "revoked on " + ossl::time_text(X509_REVOKED_get0_revocationDate(revoked)) +
                            " (" + f.crl + ")");
    }
  }
  const ossl::Key key = ossl::read_private_key(f.private_key, &err);
  if (!key) return file_error(f.private_key, err);
  // A key any user of the machine can read is a leaked identity (group read is allowed: the
  // daemon's service group).
  const auto perms = std::filesystem::status(f.private_key).permissions();
  if ((perms & (std::filesystem::perms::others_read | std::filesystem::perms::others_write)) !=
      std::filesystem::perms::none) {
    return file_error(f.private_key, "readable or writable by other users (chmod 600 or 640)");
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ossl::last_error();
    return file_error(f.private_key, "does not belong to " + f.identity_certificate);
  }

  if (!ossl::read_signed_document(f.governance, perm_ca.get(), &err)) {
    return file_error(f.governance, err + " " + f.permissions_ca);
  }
  const auto permissions = ossl::read_signed_document(f.permissions, perm_ca.get(), &err);
  if (!permissions) return file_error(f.permissions, err + " " + f.permissions_ca);
  const std::string subject = element(*permissions, "subject_name");
  if (subject != ossl::subject_text(cert.get())) {
    return file_error(f.permissions, "grants '" + subject + "', but the certificate is '" +
                                         ossl::subject_text(cert.get()) + "'");
  }
  const std::time_t now = std::time(nullptr);
  const std::time_t not_before = parse_xml_time(element(*permissions, "not_before"));
  const std::time_t not_after = parse_xml_time(element(*permissions, "not_after"));
  if (not_before < 0 || not_after < 0) return file_error(f.permissions, "validity malformed");
  if (now < not_before) return file_error(f.permissions, "grant not valid before " + element(*permissions, "not_before") + " UTC");
  if (now > not_after) return file_error(f.permissions, "grant expired on " + element(*permissions, "not_after") + " UTC");
  return "";
}

std::string describe(const SecuritySettings& s) {
  if (!s.enabled) return "OFF (dds.security: off): commands are accepted from any participant";
  return "on (identity '" + s.identity + "', PKI " + s.pki_dir + ")";
}

std::span<const Role> roles() { return kRoles; }

const Role* find_role(std::string_view name) {
  for (const auto& r : kRoles) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

std::span<const char* const> encrypted_topics() { return kEncrypted; }
std::span<const char* const> all_topics() { return kAllTopics; }

std::string security_plugin_dir() {
  const char* dir = std::getenv("PROXBASE_DDS_SECURITY_LIB_DIR");
  return dir != nullptr && *dir != '\0' ? dir : PROXBASE_DDS_SECURITY_LIB_DIR;
}

}  // namespace proxbase::comms
