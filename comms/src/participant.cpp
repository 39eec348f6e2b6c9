#include "proxbase/comms/participant.hpp"

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

namespace proxbase::comms {

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    reset();
    handle_ = other.handle_;
    other.handle_ = 0;
  }
  return *this;
}

void Entity::reset() noexcept {
  if (handle_ > 0) {
    dds_delete(handle_);
  }
  handle_ = 0;
}

dds_return_t check_dds(dds_return_t rc, std::string_view what) {
  if (rc < 0) {
    throw std::runtime_error(std::string(what) + ": " + dds_strretcode(rc));
  }
  return rc;
}

SecuritySettings insecure() { return {false, "", ""}; }

namespace {

// domain -> (identity key, live participants): one identity per domain and process.
struct IdentityTable {
  std::mutex mutex;
  std::map<std::uint32_t, std::pair<std::string, int>> domains;
};
IdentityTable& identity_table() {
  static IdentityTable table;
  return table;
}

std::string identity_key(const SecuritySettings& s) {
  if (!s.enabled) return "<no security>";
  return std::filesystem::absolute(s.pki_dir).lexically_normal().string() + "#" + s.identity;
}

void register_identity(std::uint32_t domain, const std::string& key) {
  IdentityTable& t = identity_table();
  std::lock_guard lock(t.mutex);
  auto [it, inserted] = t.domains.try_emplace(domain, key, 0);
  if (!inserted && it->second.second > 0 && it->second.first != key) {
    throw std::runtime_error("DDS domain " + std::to_string(domain) + ": this process already has a " +
                             "participant as " + it->second.first + "; a second one as " + key +
                             " would run with the first one's security (one identity per process)");
  }
  it->second.first = key;
  ++it->second.second;
}

void release_identity(std::uint32_t domain) noexcept {
  IdentityTable& t = identity_table();
  std::lock_guard lock(t.mutex);
  if (auto it = t.domains.find(domain); it != t.domains.end() && --it->second.second <= 0) {
    t.domains.erase(it);
  }
}

std::string file_uri(const std::string& path) {
  return "file:" + std::filesystem::absolute(path).lexically_normal().string();
}

struct QosDeleter {
  void operator()(dds_qos_t* q) const noexcept { dds_delete_qos(q); }
};

// The standard DDS Security properties (dds.sec.*) that make Cyclone load its plugins for this
// participant with this identity.
std::unique_ptr<dds_qos_t, QosDeleter> security_qos(const SecuritySettings& s) {
  std::unique_ptr<dds_qos_t, QosDeleter> qos(dds_create_qos());
  const SecurityFiles f = security_files(s.pki_dir, s.identity);
  const std::string lib = security_plugin_dir() + "/";
  const auto plugin = [&](const char* kind, const char* file, const char* init, const char* fini) {
    dds_qset_prop(qos.get(), (std::string("dds.sec.") + kind + ".library.path").c_str(),
                  (lib + file).c_str());
    dds_qset_prop(qos.get(), (std::string("dds.sec.") + kind + ".library.init").c_str(), init);
    dds_qset_prop(qos.get(), (std::string("dds.sec.") + kind + ".library.finalize").c_str(), fini);
  };
  plugin("auth", "libdds_security_auth.so", "init_authentication", "finalize_authentication");
  plugin("crypto", "libdds_security_crypto.so", "init_crypto", "finalize_crypto");
  plugin("access", "libdds_security_ac.so", "init_access_control", "finalize_access_control");
  dds_qset_prop(qos.get(), "dds.sec.auth.identity_ca", file_uri(f.identity_ca).c_str());
  dds_qset_prop(qos.get(), "dds.sec.auth.identity_certificate", file_uri(f.identity_certificate).c_str());
  dds_qset_prop(qos.get(), "dds.sec.auth.private_key", file_uri(f.private_key).c_str());
  dds_qset_prop(qos.get(), "dds.sec.access.permissions_ca", file_uri(f.permissions_ca).c_str());
  dds_qset_prop(qos.get(), "dds.sec.access.governance", file_uri(f.governance).c_str());
  dds_qset_prop(qos.get(), "dds.sec.access.permissions", file_uri(f.permissions).c_str());
  // Revoked identities: a peer presenting one fails the handshake (Cyclone reads it at start).
  if (!f.crl.empty()) {
    dds_qset_prop(qos.get(), "org.eclipse.cyclonedds.sec.auth.crl", file_uri(f.crl).c_str());
  }
  return qos;
}

}  // namespace

Participant::Participant(std::uint32_t domain_id, const SecuritySettings& security,
                         std::string_view config)
    : domain_id_(domain_id), secure_(security.enabled) {
  if (domain_id > 230) {
    throw std::invalid_argument("DDS domain id " + std::to_string(domain_id) +
                                " out of range 0..230");
  }
  if (std::string err = check_security(security); !err.empty()) {
    throw SecurityError(err);
  }
  const std::string key = identity_key(security);
  register_identity(domain_id, key);
  identity_key_ = key;
  try {
    if (!config.empty()) {
      const std::string text(config);
      const dds_entity_t domain = dds_create_domain(domain_id, text.c_str());
      // PRECONDITION_NOT_MET: the domain already exists in this process; its config stands.
      if (domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
        check_dds(domain, "dds_create_domain(" + std::to_string(domain_id) + ")");
      }
      if (domain > 0) {
        domain_ = Entity(domain);
      }
    }
    auto qos = security.enabled ? security_qos(security) : nullptr;
    const dds_entity_t p = dds_create_participant(domain_id, qos.get(), nullptr);
    if (p < 0 && security.enabled) {
      // check_security() passed, so Cyclone refused for a reason of its own (its log says which).
      throw std::runtime_error("dds_create_participant(" + std::to_string(domain_id) +
                               ") with DDS Security as '" + security.identity + "': " +
                               dds_strretcode(p) + " (the security plugins refused; see the lines "
                               "Cyclone logged above)");
    }
    participant_ = Entity(check_dds(p, "dds_create_participant(" + std::to_string(domain_id) + ")"));
  } catch (...) {
    participant_.reset();
    domain_.reset();
    release_identity(domain_id);
    identity_key_.clear();
    throw;
  }
}

Participant::Participant(Participant&& other) noexcept
    : domain_id_(other.domain_id_),
      secure_(other.secure_),
      identity_key_(std::move(other.identity_key_)),
      domain_(std::move(other.domain_)),
      participant_(std::move(other.participant_)) {
  other.identity_key_.clear();
}

Participant::~Participant() {
  participant_.reset();
  domain_.reset();
  if (!identity_key_.empty()) release_identity(domain_id_);
}

}  // namespace proxbase::comms
