#include "proxbase/companion/pairing.hpp"

#include <fcntl.h>
#include <openssl/rand.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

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

PairingStore::PairingStore(std::filesystem::path file) : file_(std::move(file)) {
  std::lock_guard lock(mutex_);
  load();
}

void PairingStore::load() const {
  // The file is the state shared with `proxbase-companion pair` / `unpair` (other processes):
  // read afresh by every operation.
  codes_.clear();
  devices_.clear();
  wrong_codes_ = 0;
  std::error_code ec;
  if (!std::filesystem::exists(file_, ec)) return;
  std::ifstream in(file_);
  std::stringstream text;
  text << in.rdbuf();
  const auto j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("devices") || !j["devices"].is_array()) {
    throw PairingError(file_.string() + ": not a pairing file (remove it to pair every tablet again)");
  }
  for (const auto& d : j["devices"]) {
    devices_.push_back({d.value("token_sha256", ""), d.value("name", ""), d.value("paired_at_ns", std::int64_t{0})});
  }
  for (const auto& c : j.value("codes", nlohmann::json::array())) {
    codes_.push_back({c.value("code_sha256", ""), c.value("expires_ns", std::int64_t{0})});
  }
  wrong_codes_ = j.value("wrong_codes", 0);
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
  std::filesystem::create_directories(file_.parent_path().empty() ? "." : file_.parent_path());
  const std::string tmp = file_.string() + ".tmp";
  const std::string text = j.dump(2) + "\n";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) throw PairingError(tmp + ": cannot write");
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
  std::lock_guard lock(mutex_);
  load();
  const std::int64_t now = now_ns();
  std::erase_if(codes_, [now](const Code& c) { return c.expires_ns < now; });
  codes_.push_back({hash_of(code), now + std::chrono::duration_cast<std::chrono::nanoseconds>(kCodeLifetime).count()});
  wrong_codes_ = 0;
  save();
  return code;
}

std::optional<std::string> PairingStore::redeem(const std::string& code, const std::string& device) {
  std::lock_guard lock(mutex_);
  load();
  const std::int64_t now = now_ns();
  const std::string h = hash_of(code);
  const auto it = std::find_if(codes_.begin(), codes_.end(),
                               [&](const Code& c) { return c.hash == h && c.expires_ns >= now; });
  if (it == codes_.end()) {
    if (++wrong_codes_ >= kMaxWrongCodes) {
      codes_.clear();  // someone is guessing: void every pending code
      wrong_codes_ = 0;
    }
    save();
    return std::nullopt;
  }
  codes_.erase(it);  // once
  wrong_codes_ = 0;
  std::string token = random_hex(32);
  devices_.push_back({hash_of(token), device.substr(0, 64), now});
  save();
  return token;
}

bool PairingStore::is_paired(const std::string& token) const {
  if (token.empty()) return false;
  const std::string h = hash_of(token);
  std::lock_guard lock(mutex_);
  load();
  return std::any_of(devices_.begin(), devices_.end(), [&](const Device& d) { return d.token_hash == h; });
}

void PairingStore::unpair_all() {
  std::lock_guard lock(mutex_);
  load();
  devices_.clear();
  save();
}

std::vector<std::string> PairingStore::paired_devices() const {
  std::lock_guard lock(mutex_);
  load();
  std::vector<std::string> out;
  for (const auto& d : devices_) out.push_back(d.name);
  return out;
}

}  // namespace proxbase::companion
