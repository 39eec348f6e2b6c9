// A DDS domain participant (Cyclone C API). Not for the RT thread: every call here may
// allocate, lock or do I/O. Construction failures throw std::runtime_error with Cyclone's reason.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include <dds/dds.h>

#include "proxbase/comms/security.hpp"

namespace proxbase::comms {

// Owns one Cyclone entity handle; deletes it (and its children) on destruction.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity() { reset(); }
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const { return handle_; }
  void reset() noexcept;

 private:
  dds_entity_t handle_ = 0;
};

// Throws std::runtime_error("<what>: <Cyclone reason>") when rc < 0; returns rc otherwise.
dds_return_t check_dds(dds_return_t rc, std::string_view what);

// A participant refused because its credentials failed check_security() (the message names the
// file); other construction failures are plain std::runtime_error.
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Settings for a participant that runs without DDS Security: tests of DDS mechanics and an
// operator's explicit `dds.security: off`. Never the default of anything.
SecuritySettings insecure();

class Participant {
 public:
  // domain_id: DDS domain (0..230). security: the identity this participant authenticates as
  // (check_security() runs first; a failure throws SecurityError with its message), or insecure().
  // config: Cyclone configuration, either XML text ("<CycloneDDS>...") or a "file://..." URI;
  // empty = CYCLONEDDS_URI or Cyclone's defaults (see use_default_config_if_unset() in
  // config.hpp). A config applies to the whole domain in this process and only when this is the
  // first participant of that domain here.
  //
  // One process holds one security identity per domain (Cyclone 0.10 would run every further
  // participant as the first one): a participant asking for another identity, or for none beside
  // a secured one, throws std::runtime_error while the first one lives.
  Participant(std::uint32_t domain_id, const SecuritySettings& security,
              std::string_view config = {});
  ~Participant();
  Participant(Participant&& other) noexcept;
  Participant& operator=(Participant&&) = delete;

  dds_entity_t handle() const { return participant_.get(); }
  std::uint32_t domain_id() const { return domain_id_; }
  bool secure() const { return secure_; }

 private:
  std::uint32_t domain_id_;
  bool secure_ = false;
  std::string identity_key_;  // what this participant registered in the process-wide table
  Entity domain_;       // set only when this participant created the domain with a config
  Entity participant_;  // declared after domain_: destroyed first
};

}  // namespace proxbase::comms
