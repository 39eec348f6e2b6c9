// Pairing of tablets with the companion. `proxbase-companion pair` makes a one-time code (six
// digits, valid kCodeLifetime, usable once); a browser that enters it gets a token that it keeps
// and shows on every connection. Only a paired browser may start approaches, reset or answer;
// any browser may press Stop (stopping is always safe, and never needs pairing).
//
// Stored in one JSON file (mode 0600, written beside and renamed, so a crash leaves the old or
// the new file, never half of one): codes and tokens only as SHA-256 hashes, so the file alone
// lets nobody pair or pose as a paired tablet. The pairing survives restarts.
//
// Guessing: a code has a million values, and the page lets anyone on the home network try. After
// kMaxWrongCodes wrong codes in a row (kept in the file, so a restart does not reset the count)
// every pending code is void and a new one must be made with `pair`: a guesser then has at most
// kMaxWrongCodes / 10^6 chance per code made. A correct code also clears the count.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace proxbase::companion {

class PairingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class PairingStore {
 public:
  static constexpr std::chrono::minutes kCodeLifetime{10};
  static constexpr int kMaxWrongCodes = 5;

  // Loads `file` if it exists (a corrupt file is a PairingError naming it, never silently
  // replaced: the paired tablets would be lost).
  explicit PairingStore(std::filesystem::path file);

  // A new one-time code (replaces none: several may be pending).
  std::string new_code();
  // Redeems a code once: the new token for the tablet (named `device`), or empty when the code is
  // unknown, used or expired (a wrong code counts towards kMaxWrongCodes).
  std::optional<std::string> redeem(const std::string& code, const std::string& device);
  bool is_paired(const std::string& token) const;
  // Forgets every paired tablet (a lost tablet: pair the others again).
  void unpair_all();
  std::vector<std::string> paired_devices() const;

 private:
  struct Code {
    std::string hash;
    std::int64_t expires_ns = 0;
  };
  struct Device {
    std::string token_hash;
    std::string name;
    std::int64_t paired_at_ns = 0;
  };
  void load() const;  // (re)reads the file: the caller holds mutex_
  void save() const;

  std::filesystem::path file_;
  mutable std::mutex mutex_;
  mutable std::vector<Code> codes_;      // as last read from file_
  mutable std::vector<Device> devices_;
  mutable int wrong_codes_ = 0;          // wrong codes in a row since the last good or new code
};

}  // namespace proxbase::companion
