#include "proxbase/comms/participant.hpp"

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

Participant::Participant(std::uint32_t domain_id, std::string_view config)
    : domain_id_(domain_id) {
  if (domain_id > 232) {
    throw std::invalid_argument("DDS domain id " + std::to_string(domain_id) +
                                " out of range 0..232");
  }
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
  participant_ = Entity(check_dds(dds_create_participant(domain_id, nullptr, nullptr),
                                  "dds_create_participant(" + std::to_string(domain_id) + ")"));
}

Participant::~Participant() = default;

}  // namespace proxbase::comms
