#include "proxbase/companion/pairing.hpp"

#include <fcntl.h>
#include <openssl/rand.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "proxbase/companion/messages.hpp"
#include "proxbase/personalize/preference_store.hpp"

namespace proxbase::companion {
namespace {

std::string hash_of(const std::string& secret) {
  return personalize::sha256_hex(reinterpret_cast<const std::uint8_t*>(secret.data()),
                                 secret.size());
}

std::int64_t now_ns() { return personalize::wall_clock_ns(); }

std::string random_hex(std::size_t bytes) {
  std::vector<unsigned char> b(bytes);
  if (RAND_bytes(b.data(), static_cast<int>(b.size())) != 1) throw PairingError("no randomness (RAND_bytes)");
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (unsigned char c : b) {
    out += kHex[c >> 4];
    out += kHex[c & 15];
  }
  return out;
}

}  // namespace

// flock(2) on a lock file beside the pairing file (never renamed, so every process locks the
// same inode). Blocks until granted: the other holder is a short read-change-write.
class PairingStore::FileLock {
 public:
  FileLock(const std::filesystem::path& file, bool exclusive) {
    const std::string path = file.string() + ".lock";
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path().empty() ? "." : file.parent_path(), ec);
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0600);
    if (fd_ < 0) throw PairingError(path + ": cannot open the lock: " + std::strerror(errno));
    while (::flock(fd_, exclusive ? LOCK_EX : LOCK_SH) != 0) {
      if (errno != EINTR) {
        const int e = errno;
        ::close(fd_);
        throw PairingError(path + ": cannot lock: " + std::strerror(e));
      }
    }
  }
  ~FileLock() { ::close(fd_); }  // closing releases the lock
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_ = -1;
};

// The store's mutex and the file's lock, taken together (in this order, everywhere), with the
// file read afresh under them: what every operation starts with.
class PairingStore::Held {
 public:
  enum Kind : bool { kRead = false, kChange = true };
  Held(const PairingStore& store, Kind kind) : lock_(store.mutex_), file_lock_(store.file_, kind) { store.load(); }

 private:
  std::lock_guard<std::mutex> lock_;
  FileLock file_lock_;
};

std::string PairingStore::token_hash(const std::string& token) { return hash_of(token); }

PairingStore::PairingStore(std::filesystem::path file) : file_(std::move(file)) {
  const Held held(*this, Held::kRead);
}

void PairingStore::load() const {
  // The file is the state shared with `proxbase-companion pair` / `unpair` (other processes):
  // read afresh by every operation.
  codes_.clear();
  devices_.clear();
  wrong_codes_ = 0;
  wrong_by_address_.clear();
  std::error_code ec;
  if (!std::filesystem::exists(file_, ec)) {
    if (ec) throw PairingError(file_.string() + ": cannot read: " + ec.message());
    return;
  }
  std::ifstream in(file_);
  // A file that cannot be opened (out of descriptors, permissions) is not a corrupt one.
  if (!in) throw PairingError(file_.string() + ": cannot read: " + std::strerror(errno));
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) throw PairingError(file_.string() + ": cannot read");
  const auto j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("devices") || !j["devices"].is_array()) {
    throw PairingError(file_.string() + ": not a pairing file (remove it to pair every tablet again)");
  }
  try {
    for (const auto& d : j["devices"]) {
      devices_.push_back({d.at("token_sha256").get<std::string>(), d.value("name", ""),
                          d.value("paired_at_ns", std::int64_t{0})});
    }
    for (const auto& c : j.value("codes", nlohmann::json::array())) {
      codes_.push_back({c.at("code_sha256").get<std::string>(), c.value("expires_ns", std::int64_t{0})});
    }
    wrong_codes_ = j.value("wrong_codes", 0);
    const auto by_address = j.value("wrong_by_address", nlohmann::json::object());
    for (const auto& [address, n] : by_address.items()) wrong_by_address_.emplace_back(address, n.get<int>());
  } catch (const nlohmann::json::exception& e) {
    throw PairingError(file_.string() + ": not a pairing file (" + e.what() + "; remove it to pair every tablet again)");
  }
}

void PairingStore::save() const {
  nlohmann::json j;
  j["devices"] = nlohmann::json::array();
  for (const auto& d : devices_) {
    j["devices"].push_back({{"token_sha256", d.token_hash}, {"name", d.name}, {"paired_at_ns", d.paired_at_ns}});
  }
  j["codes"] = nlohmann::json::array();
  for (const auto& c : codes_) j["codes"].push_back({{"code_sha256", c.hash}, {"expires_ns", c.expires_ns}});
  j["wrong_codes"] = wrong_codes_;
  j["wrong_by_address"] = nlohmann::json::object();
  for (const auto& [address, n] : wrong_by_address_) j["wrong_by_address"][address] = n;
  std::filesystem::create_directories(file_.parent_path().empty() ? "." : file_.parent_path());
  const std::string tmp = file_.string() + ".tmp";  // only ever written under the exclusive lock
  const std::string text = j.dump(2) + "\n";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) throw PairingError(tmp + ": cannot write: " + std::strerror(errno));
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) &&
                  ::fsync(fd) == 0;
  ::close(fd);
  if (!ok || std::rename(tmp.c_str(), file_.c_str()) != 0) throw PairingError(file_.string() + ": write failed");
}

std::string PairingStore::new_code() {
  std::uint32_t r = 0;
  if (RAND_bytes(reinterpret_cast<unsigned char*>(&r), sizeof r) != 1) throw PairingError("no randomness (RAND_bytes)");
  char code[8];
  std::snprintf(code, sizeof code, "%06u", r % 1'000'000u);
  const Held held(*this, Held::kChange);
  const std::int64_t now = now_ns();
  std::erase_if(codes_, [now](const Code& c) { return c.expires_ns < now; });
  codes_.push_back({hash_of(code), now + std::chrono::duration_cast<std::chrono::nanoseconds>(kCodeLifetime).count()});
  wrong_codes_ = 0;
  wrong_by_address_.clear();
  save();
  return code;
}

std::optional<std::string> PairingStore::redeem(const std::string& code, const std::string& device,
                                                const std::string& address, Refusal* why) {
  const Held held(*this, Held::kChange);
  const std::int64_t now = now_ns();
  auto counted = std::find_if(wrong_by_address_.begin(), wrong_by_address_.end(),
                              [&](const auto& a) { return a.first == address; });
  if (counted != wrong_by_address_.end() && counted->second >= kMaxWrongCodesPerAddress) {
    if (why) *why = Refusal::kAddressBlocked;
    return std::nullopt;  // not tried: this address has had its tries for the codes made
  }
  const std::string h = hash_of(code);
  const auto it = std::find_if(codes_.begin(), codes_.end(),
                               [&](const Code& c) { return c.hash == h && c.expires_ns >= now; });
  if (it == codes_.end()) {
    if (why) *why = Refusal::kWrongCode;
    if (counted == wrong_by_address_.end()) {
      wrong_by_address_.emplace_back(address.substr(0, 64), 0);
      counted = std::prev(wrong_by_address_.end());
    }
    ++counted->second;
    if (++wrong_codes_ >= kMaxWrongCodes) {
      codes_.clear();  // someone is guessing from many places: void every pending code
    }
    save();
    return std::nullopt;
  }
  codes_.erase(it);  // once
  if (counted != wrong_by_address_.end()) wrong_by_address_.erase(counted);
  std::string token = random_hex(32);
  devices_.push_back({hash_of(token), std::string(utf8_prefix(device, 256)), now});
  save();
  if (why) *why = Refusal::kNone;
  return token;
}

bool PairingStore::is_paired(const std::string& token) const {
  if (token.empty()) return false;
  const std::string h = hash_of(token);
  const Held held(*this, Held::kRead);
  return std::any_of(devices_.begin(), devices_.end(), [&](const Device& d) { return d.token_hash == h; });
}

std::vector<std::string> PairingStore::paired_token_hashes() const {
  const Held held(*this, Held::kRead);
  std::vector<std::string> out;
  for (const auto& d : devices_) out.push_back(d.token_hash);
  return out;
}

void PairingStore::unpair_all() {
  const Held held(*this, Held::kChange);
  devices_.clear();
  save();
}

int PairingStore::unpair(const std::string& device) {
  const Held held(*this, Held::kChange);
  const auto n = std::erase_if(devices_, [&](const Device& d) { return d.name == device; });
  if (n > 0) save();
  return static_cast<int>(n);
}

std::vector<std::string> PairingStore::paired_devices() const {
  const Held held(*this, Held::kRead);
  std::vector<std::string> out;
  for (const auto& d : devices_) out.push_back(d.name);
  return out;
}

}  // namespace proxbase::companion
