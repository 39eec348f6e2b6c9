// Pairing of tablets with the companion. `proxbase-companion pair` makes a one-time code (six
// digits, valid kCodeLifetime, usable once); a browser that enters it gets a token that it keeps
// and shows on every connection. Only a paired browser may start approaches, reset or answer;
// any browser may press Stop (stopping is always safe, and never needs pairing).
//
// Stored in one JSON file (mode 0600, written beside and renamed, so a crash leaves the old or
// the new file, never half of one): codes and tokens only as SHA-256 hashes, so the file alone
// lets nobody pair or pose as a paired tablet. The pairing survives restarts.
//
// Guessing: a code has a million values, and the page lets anyone on the home network try.
// Wrong codes are counted per address and in all since the last code was made (kept in the file,
// so a restart does not reset them): an address with kMaxWrongCodesPerAddress wrong codes may
// try no more until a new code is made, and kMaxWrongCodes wrong codes in all void every pending
// code. A guesser then has at most kMaxWrongCodes / 10^6 chance per code made, and a stranger at
// one address (or a few) cannot lock the owner's tablet out: it keeps its own tries. (The
// companion also lets each connection try only twice a second.)
//
// One writer at a time: every change (the server's and `proxbase-companion pair|unpair`'s, other
// processes) holds an exclusive flock on <file>.lock across read, change and rename, and every
// read a shared one, so no update is lost and nobody reads half a file.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <utility>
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
  static constexpr int kMaxWrongCodesPerAddress = 5;
  static constexpr int kMaxWrongCodes = 20;

  // Loads `file` if it exists (a corrupt file is a PairingError naming it, never silently
  // replaced: the paired tablets would be lost).
  explicit PairingStore(std::filesystem::path file);

  // A new one-time code (replaces none: several may be pending).
  std::string new_code();
  enum class Refusal { kNone, kWrongCode, kAddressBlocked };
  // Redeems a code once: the new token for the tablet (named `device`), or empty when the code is
  // unknown, used or expired (counted against `address` and in all), or `address` has had
  // kMaxWrongCodesPerAddress wrong codes since the last code was made (not tried at all).
  std::optional<std::string> redeem(const std::string& code, const std::string& device,
                                    const std::string& address = "local", Refusal* why = nullptr);
  bool is_paired(const std::string& token) const;
  // The SHA-256 of a token, as the file keeps it; the hashes of the tablets paired now.
  static std::string token_hash(const std::string& token);
  std::vector<std::string> paired_token_hashes() const;
  // Forgets every paired tablet (a lost tablet: pair the others again); or the ones named
  // `device` (returns how many).
  void unpair_all();
  int unpair(const std::string& device);
  std::vector<std::string> paired_devices() const;
  const std::filesystem::path& file() const noexcept { return file_; }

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
  class FileLock;      // flock on <file>.lock, shared or exclusive
  class Held;          // mutex_ and a FileLock, and the file loaded: every operation's start
  void load() const;  // (re)reads the file: the caller holds mutex_ and a FileLock
  void save() const;  // the caller holds mutex_ and an exclusive FileLock

  std::filesystem::path file_;
  mutable std::mutex mutex_;
  mutable std::vector<Code> codes_;      // as last read from file_
  mutable std::vector<Device> devices_;
  mutable int wrong_codes_ = 0;          // wrong codes in all since the last new code
  mutable std::vector<std::pair<std::string, int>> wrong_by_address_;  // since the last new code
};

}  // namespace proxbase::companion
