// DDS Security for a participant: which identity it runs as, the files that identity is made of,
// the check that refuses a broken or expired set with the file named, and the role table that
// says which topics each kind of participant may write and read.
//
// The enforcement is Cyclone DDS's own security plugins (authentication PKI-DH, access control,
// AES-GCM-GMAC crypto), loaded per participant from the QoS properties apply_security() sets.
// check_security() runs first so that a bad set of files fails with the file and the reason
// instead of Cyclone's "dds_create_participant: Error"; Cyclone still verifies everything itself.
//
// Cyclone 0.10 applies one security configuration per domain and process: the first secured
// participant's. A second participant in the same process asking for another identity would
// silently run as the first, so Participant refuses it (see participant.hpp).
//
// Not for the RT thread (file I/O, OpenSSL).
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace proxbase::comms {

// dds.security in a configuration: enabled with a PKI folder and an identity in it, or off
// (an explicit, announced choice).
struct SecuritySettings {
  bool enabled = true;
  std::string pki_dir;   // written by `proxbase security init`
  std::string identity;  // a participant of that PKI (`proxbase security add`)
};

// The files of one identity inside a PKI folder (layout of `proxbase security init`).
struct SecurityFiles {
  std::string identity_ca;           // identity_ca.pem
  std::string permissions_ca;        // permissions_ca.pem
  std::string governance;            // governance.p7s (S/MIME, signed by the permissions CA)
  std::string identity_certificate;  // identities/<name>/cert.pem
  std::string private_key;           // identities/<name>/key.pem
  std::string permissions;           // identities/<name>/permissions.p7s
  std::string crl;                   // identity_ca.crl: revoked identities (`security revoke`);
                                     // "" when the PKI has revoked none
};

SecurityFiles security_files(std::string_view pki_dir, std::string_view identity);

// "" when the identity's files exist, parse, chain to their CAs, are within their validity and
// not revoked (the CRL, when there is one, signed by the identity CA), the
// private key is not open to other users, and the signed documents verify against the
// permissions CA and name this identity; otherwise one message naming the file and what is
// wrong with it.
std::string check_security(const SecuritySettings& settings);

// One line for logs and start-up banners: "on (identity 'daemon', PKI /etc/proxbase/pki)" or
// "OFF (dds.security: off)".
std::string describe(const SecuritySettings& settings);

// Who may do what on the bus. A participant's permissions document grants the union of its
// roles' topics and denies everything else.
struct Role {
  std::string_view name;
  std::string_view purpose;
  std::span<const char* const> publish;    // topic names (topic::k*)
  std::span<const char* const> subscribe;
};

std::span<const Role> roles();
const Role* find_role(std::string_view name);

// Topics carrying a person's data (where they are, who is approached, their stops, their answers,
// their comfort): the governance encrypts their payload. The others (Stop, Reset, BaseState) are
// signed (authenticated, tamper-evident) but readable by a party holding a valid identity.
std::span<const char* const> encrypted_topics();
std::span<const char* const> all_topics();

// The shared libraries of Cyclone's security plugins (Debian: libddsc0debian/), overridable
// with PROXBASE_DDS_SECURITY_LIB_DIR.
std::string security_plugin_dir();

}  // namespace proxbase::comms
