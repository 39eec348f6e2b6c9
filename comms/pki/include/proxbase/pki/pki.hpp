// Provisioning of the DDS Security PKI (`proxbase security init|add|show`): an identity CA and a
// permissions CA, the governance document signed by the permissions CA, and per participant an
// identity certificate, its private key and a permissions document granting its roles' topics
// (comms/security.hpp: roles()). Keys are EC P-256, signatures ECDSA-SHA256; documents are S/MIME
// signed as Cyclone DDS's access-control plugin reads them. Everything through the OpenSSL
// library; nothing here runs on the robot's control path.
//
// Layout of a PKI folder (what comms::security_files() expects):
//   identity_ca.pem  permissions_ca.pem  governance.xml  governance.p7s
//   private/identity_ca.key.pem  private/permissions_ca.key.pem      (0600, folder 0700)
//   identities/<name>/cert.pem  key.pem (0600)  permissions.xml  permissions.p7s
//   identity_ca.crl  (once something was revoked)
#pragma once

#include <cstdint>
#include <ctime>
#include <stdexcept>
#include <string>
#include <vector>

namespace proxbase::pki {

class PkiError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct IdentityOptions {
  std::time_t not_before = 0;  // 0 = now
  long days = 365;             // certificate and grant validity
};

struct InitOptions {
  long ca_days = 3650;
  IdentityOptions identity;     // for the default participants
  std::uint32_t domain_min = 0;  // domains the governance and the grants cover
  std::uint32_t domain_max = 230;
  // Also add one participant per robot role, named after it (daemon, companion, tracker,
  // observer; not the rig's 'simulator').
  bool default_identities = true;
};

// Creates DIR (absent or empty) with both CAs, the signed governance and, by default, one
// participant per role. Throws PkiError naming the file on failure.
void init_pki(const std::string& dir, const InitOptions& options = {});

// Adds participant NAME with the union of `roles` (at least one; names from roles()), replacing
// an earlier participant of that name. Throws PkiError (unknown role, bad name, no such PKI).
void add_identity(const std::string& dir, const std::string& name,
                  const std::vector<std::string>& roles, const IdentityOptions& options = {});

// Revokes participant NAME: its certificate's serial goes into identity_ca.crl (signed by the
// identity CA, valid as long as the CA), which every participant of this PKI loads at start: a
// lost or stolen device is refused even with its own copy of its credentials. Participants
// already running keep their matches until restarted.
void revoke_identity(const std::string& dir, const std::string& name);

// The companion's HTTPS certificate: a self-signed EC P-256 server certificate (CN = the first
// name) whose subjectAltName lists every DNS name and IP address given, valid `days`; the key is
// written mode 0600. Replaces both files atomically. Throws PkiError naming the file.
void make_tls_certificate(const std::string& cert_path, const std::string& key_path,
                          const std::vector<std::string>& dns_names,
                          const std::vector<std::string>& ip_addresses, long days = 825);

struct IdentityInfo {
  std::string name;
  std::vector<std::string> roles;
  std::string subject;
  std::time_t not_after = 0;
  std::string problem;  // "" = comms::check_security() accepts this identity
  std::vector<std::string> publish, subscribe;
};

struct PkiInfo {
  std::string identity_ca_subject, permissions_ca_subject;
  std::time_t identity_ca_not_after = 0, permissions_ca_not_after = 0;
  std::string governance_problem;  // "" = signed by the permissions CA
  std::vector<IdentityInfo> identities;
};

PkiInfo inspect_pki(const std::string& dir);
// The table `proxbase security show` prints: who may write and read what, and until when.
std::string format_pki(const PkiInfo& info);

// The documents, before signing (exposed for tests and `show`).
std::string governance_xml(std::uint32_t domain_min, std::uint32_t domain_max);

}  // namespace proxbase::pki
