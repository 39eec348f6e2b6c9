// A throw-away DDS Security PKI for one test process, made at first use under a fresh folder in
// /tmp: the four role identities of `proxbase security init`, plus 'in-process' (every role: a
// test process that holds the daemon and the test's own endpoints runs as one identity) and
// 'lost-tablet' (a companion, revoked). And a
// second, unrelated PKI ("rogue": another identity CA, another permissions CA).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include "proxbase/pki/pki.hpp"

namespace proxbase::testing {

inline std::string make_throwaway_pki(const char* tag) {
  std::string pattern = std::string("/tmp/proxbase_pki_") + tag + "_XXXXXX";
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  const std::string dir = pattern + "/pki";
  pki::InitOptions o;
  o.identity.days = 2;
  o.ca_days = 2;
  pki::init_pki(dir, o);
  pki::add_identity(dir, "in-process", {"daemon", "companion", "tracker", "observer"}, o.identity);
  // A tablet that was lost: a companion whose certificate is on the revocation list.
  pki::add_identity(dir, "lost-tablet", {"companion"}, o.identity);
  pki::revoke_identity(dir, "lost-tablet");
  return dir;
}

inline const std::string& test_pki() {
  static const std::string dir = make_throwaway_pki("test");
  return dir;
}

inline const std::string& rogue_pki() {
  static const std::string dir = make_throwaway_pki("rogue");
  return dir;
}

}  // namespace proxbase::testing
