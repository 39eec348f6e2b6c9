// Model file v1 (layout in model_file.hpp). Not RT: allocates, does I/O, throws.
#include "proxbase/proxemics/model_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

namespace proxbase::proxemics {
namespace {

static_assert(std::endian::native == std::endian::little,
              "model file I/O assumes a little-endian host (the file is little-endian)");

constexpr std::array<char, 4> kMagic = {'P', 'X', 'B', 'M'};
constexpr std::uint32_t kMaxLayers = 16;
constexpr std::uint32_t kMaxWidth = 4096;

std::array<std::uint32_t, 256> make_crc_table() noexcept {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    table[i] = c;
  }
  return table;
}

class Writer {
 public:
  void u32(std::uint32_t v) { raw(&v, sizeof v); }
  void f32(float v) { raw(&v, sizeof v); }
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes_.insert(bytes_.end(), b, b + n);
  }
  std::vector<std::uint8_t>& bytes() { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
};

class Reader {
 public:
  Reader(std::span<const std::uint8_t> bytes, std::size_t end) : bytes_(bytes), end_(end) {}
  std::uint32_t u32(const char* what) {
    std::uint32_t v;
    raw(&v, sizeof v, what);
    return v;
  }
  float f32(const char* what) {
    float v;
    raw(&v, sizeof v, what);
    return v;
  }
  void raw(void* p, std::size_t n, const char* what) {
    if (end_ - pos_ < n) {
      throw ModelFileError(std::string("model file truncated: ran out of bytes reading ") + what +
                           " at offset " + std::to_string(pos_));
    }
    std::memcpy(p, bytes_.data() + pos_, n);
    pos_ += n;
  }
  std::size_t pos() const { return pos_; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t end_;
  std::size_t pos_ = 0;
};

std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08x", v);
  return std::string(buf);
}

// Walks the layer headers and throws when the file is shorter or longer than they declare.
void check_declared_size(std::span<const std::uint8_t> bytes, std::size_t fixed_header,
                         std::uint32_t version) {
  std::uint32_t layer_count;
  std::memcpy(&layer_count, bytes.data() + 8, 4);
  if (layer_count == 0 || layer_count > kMaxLayers) {
    throw ModelFileError("model has wrong shape: layer count " + std::to_string(layer_count));
  }
  std::size_t pos = fixed_header;
  for (std::uint32_t i = 0; i < layer_count; ++i) {
    if (bytes.size() < pos + 12) {
      throw ModelFileError("model file truncated inside layer " + std::to_string(i) + " header");
    }
    std::uint32_t in, out;
    std::memcpy(&in, bytes.data() + pos, 4);
    std::memcpy(&out, bytes.data() + pos + 4, 4);
    if (in == 0 || out == 0 || in > kMaxWidth || out > kMaxWidth) {
      throw ModelFileError("model has wrong shape: layer " + std::to_string(i) + " is " +
                           std::to_string(out) + "x" + std::to_string(in));
    }
    pos += 12 + 4 * (static_cast<std::size_t>(in) * out + out);
  }
  if (version >= 2) {
    if (bytes.size() < pos + 4) {
      throw ModelFileError("model file truncated before the bearing correction");
    }
    std::uint32_t count;
    std::memcpy(&count, bytes.data() + pos, 4);
    if (count != 0 && count != static_cast<std::uint32_t>(kBearingCorrectionKnots)) {
      throw ModelFileError("model has a bearing correction of " + std::to_string(count) +
                           " values, expected 0 or " + std::to_string(kBearingCorrectionKnots));
    }
    pos += 4 + 4 * static_cast<std::size_t>(count);
  }
  if (bytes.size() < pos + 4) {
    throw ModelFileError("model file truncated: " + std::to_string(bytes.size()) +
                         " bytes, the layers declare " + std::to_string(pos + 4));
  }
  if (bytes.size() > pos + 4) {
    throw ModelFileError("model file has " + std::to_string(bytes.size() - pos - 4) +
                         " trailing bytes after the CRC");
  }
}

void validate_shape(const ModelData& m) {
  if (m.layers.empty()) throw ModelFileError("model has wrong shape: no layers");
  int expect_in = kFeatureCount;
  for (std::size_t i = 0; i < m.layers.size(); ++i) {
    const LayerData& l = m.layers[i];
    const std::string where = "layer " + std::to_string(i);
    if (l.in != expect_in) {
      throw ModelFileError("model has wrong shape: " + where + " takes " + std::to_string(l.in) +
                           " inputs, expected " + std::to_string(expect_in));
    }
    if (l.out <= 0 || l.out > static_cast<int>(kMaxWidth)) {
      throw ModelFileError("model has wrong shape: " + where + " has " + std::to_string(l.out) +
                           " outputs");
    }
    if (l.weight.size() != static_cast<std::size_t>(l.in) * static_cast<std::size_t>(l.out) ||
        l.bias.size() != static_cast<std::size_t>(l.out)) {
      throw ModelFileError("model has wrong shape: " + where + " weight/bias sizes do not match " +
                           std::to_string(l.out) + "x" + std::to_string(l.in));
    }
    if (l.activation != Activation::kIdentity && l.activation != Activation::kRelu) {
      throw ModelFileError("model has wrong shape: " + where + " has unknown activation " +
                           std::to_string(static_cast<std::uint32_t>(l.activation)));
    }
    for (float w : l.weight) {
      if (!std::isfinite(w)) throw ModelFileError("model has non-finite weights in " + where);
    }
    for (float b : l.bias) {
      if (!std::isfinite(b)) throw ModelFileError("model has non-finite biases in " + where);
    }
    expect_in = l.out;
  }
  if (expect_in != kScoreClasses) {
    throw ModelFileError("model has wrong shape: output layer has " + std::to_string(expect_in) +
                         " outputs, expected " + std::to_string(kScoreClasses));
  }
  if (m.layers.back().activation != Activation::kIdentity) {
    throw ModelFileError("model has wrong shape: output layer must be identity (logits)");
  }
  for (int i = 0; i < kFeatureCount; ++i) {
    if (!std::isfinite(m.feature_mean[i]) || !std::isfinite(m.feature_std[i]) ||
        !(m.feature_std[i] > 0.0f)) {
      throw ModelFileError(std::string("model has invalid normalisation for feature ") +
                           kFeatureNames[i] + " (std must be finite and > 0)");
    }
  }
  if (m.sg_window < 1 || m.sg_window % 2 == 0 || m.sg_window > kScoreClasses || m.sg_order < 0 ||
      (m.sg_window > 1 && m.sg_order >= m.sg_window)) {
    throw ModelFileError("model has invalid smoothing parameters: window " +
                         std::to_string(m.sg_window) + ", order " + std::to_string(m.sg_order));
  }
  if (m.score_mode != ScoreMode::kExpectation && m.score_mode != ScoreMode::kArgmax) {
    throw ModelFileError("model has unknown score mode");
  }
  if (!std::isfinite(m.tau_default)) throw ModelFileError("model has non-finite tau_default");
  if (!m.bearing_correction_m.empty()) {
    if (m.bearing_correction_m.size() != static_cast<std::size_t>(kBearingCorrectionKnots)) {
      throw ModelFileError("model has a bearing correction of " +
                           std::to_string(m.bearing_correction_m.size()) + " values, expected " +
                           std::to_string(kBearingCorrectionKnots));
    }
    for (float v : m.bearing_correction_m) {
      if (!std::isfinite(v) || std::fabs(v) > kMaxBearingCorrectionM) {
        throw ModelFileError("model has a bearing correction value outside +-" +
                             std::to_string(kMaxBearingCorrectionM) + " m (or not finite)");
      }
    }
  }
}

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) c = table[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::vector<std::uint8_t> serialize_model(const ModelData& model) {
  validate_shape(model);
  Writer w;
  w.raw(kMagic.data(), kMagic.size());
  const bool corrected = !model.bearing_correction_m.empty();
  w.u32(corrected ? 2u : 1u);
  w.u32(static_cast<std::uint32_t>(model.layers.size()));
  w.u32(model.model_version_id);
  for (float v : model.feature_mean) w.f32(v);
  for (float v : model.feature_std) w.f32(v);
  w.u32(static_cast<std::uint32_t>(model.sg_window));
  w.u32(static_cast<std::uint32_t>(model.sg_order));
  w.u32(static_cast<std::uint32_t>(model.score_mode));
  w.f32(model.tau_default);
  for (const LayerData& l : model.layers) {
    w.u32(static_cast<std::uint32_t>(l.in));
    w.u32(static_cast<std::uint32_t>(l.out));
    w.u32(static_cast<std::uint32_t>(l.activation));
    for (float v : l.weight) w.f32(v);
    for (float v : l.bias) w.f32(v);
  }
  if (corrected) {
    w.u32(static_cast<std::uint32_t>(model.bearing_correction_m.size()));
    for (float v : model.bearing_correction_m) w.f32(v);
  }
  const std::uint32_t crc = crc32(w.bytes().data(), w.bytes().size());
  w.u32(crc);
  return std::move(w.bytes());
}

ModelData parse_model_bytes(std::span<const std::uint8_t> bytes) {
  // Header checks come first so a foreign or future file gets the specific message, then the
  // CRC over everything, then the structure (a CRC-valid file can still be the wrong shape).
  if (bytes.size() < kMagic.size() + 4) {
    throw ModelFileError("model file truncated: " + std::to_string(bytes.size()) +
                         " bytes is shorter than the header");
  }
  if (std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0) {
    throw ModelFileError("not a proxbase model file: bad magic (expected \"PXBM\")");
  }
  std::uint32_t version;
  std::memcpy(&version, bytes.data() + 4, 4);
  if (version < kOldestModelFileVersion || version > kModelFileVersion) {
    throw ModelFileError("unsupported model file version " + std::to_string(version) +
                         " (this build reads versions " + std::to_string(kOldestModelFileVersion) +
                         " to " + std::to_string(kModelFileVersion) + ")");
  }
  constexpr std::size_t kFixedHeader = 4 + 4 * 3 + 4 * kFeatureCount * 2 + 4 * 4;
  if (bytes.size() < kFixedHeader + 4) {
    throw ModelFileError("model file truncated: " + std::to_string(bytes.size()) +
                         " bytes is shorter than the fixed header");
  }
  // A CRC-valid file is parsed; a CRC-invalid one is told apart into "truncated" (the layer
  // headers declare more bytes than there are) and "corrupted" (everything else).
  const std::size_t body = bytes.size() - 4;
  std::uint32_t stored;
  std::memcpy(&stored, bytes.data() + body, 4);
  const std::uint32_t computed = crc32(bytes.data(), body);
  if (stored != computed) {
    check_declared_size(bytes, kFixedHeader, version);
    throw ModelFileError("model file CRC mismatch (corrupted): stored 0x" + hex(stored) +
                         ", computed 0x" + hex(computed));
  }
  check_declared_size(bytes, kFixedHeader, version);
  Reader r(bytes, body);
  std::uint8_t magic[4];
  r.raw(magic, 4, "magic");
  r.u32("version");
  const std::uint32_t layer_count = r.u32("layer count");
  ModelData m;
  m.model_version_id = r.u32("model version id");
  for (float& v : m.feature_mean) v = r.f32("feature mean");
  for (float& v : m.feature_std) v = r.f32("feature std");
  m.sg_window = static_cast<int>(r.u32("sg window"));
  m.sg_order = static_cast<int>(r.u32("sg order"));
  m.score_mode = static_cast<ScoreMode>(r.u32("score mode"));
  m.tau_default = r.f32("tau");
  m.layers.resize(layer_count);
  for (LayerData& l : m.layers) {
    l.in = static_cast<int>(r.u32("layer in"));
    l.out = static_cast<int>(r.u32("layer out"));
    l.activation = static_cast<Activation>(r.u32("activation"));
    l.weight.resize(static_cast<std::size_t>(l.in) * static_cast<std::size_t>(l.out));
    r.raw(l.weight.data(), l.weight.size() * 4, "weights");
    l.bias.resize(static_cast<std::size_t>(l.out));
    r.raw(l.bias.data(), l.bias.size() * 4, "biases");
  }
  if (version >= 2) {
    const std::uint32_t count = r.u32("bearing correction count");
    m.bearing_correction_m.resize(count);
    r.raw(m.bearing_correction_m.data(), m.bearing_correction_m.size() * 4, "bearing correction");
  }
  validate_shape(m);
  return m;
}

ModelData load_model_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  auto refuse = [&](const std::string& why) {
    return ModelFileError("model file " + name + ": " + why);
  };
  // O_NONBLOCK: opening a FIFO without a writer would otherwise block forever (in the daemon's
  // watcher thread too); it has no effect on the read() of a regular file, the only kind read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw refuse(std::string("cannot open: ") + std::strerror(errno));
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  // fstat of the opened fd, not stat of the path: no window for the path to change in between.
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw refuse(std::string("cannot stat: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) {
    const char* kind = S_ISDIR(st.st_mode)    ? "a directory"
                       : S_ISFIFO(st.st_mode) ? "a FIFO"
                       : S_ISCHR(st.st_mode)  ? "a character device"
                       : S_ISBLK(st.st_mode)  ? "a block device"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "not a regular file";
    throw refuse(std::string("is ") + kind + ", not a regular file");
  }
  const auto too_large = [&](const std::string& size) {
    return refuse(size + " bytes is larger than the limit of " +
                  std::to_string(kMaxModelFileBytes) + " bytes (kMaxModelFileBytes)");
  };
  if (static_cast<std::uintmax_t>(st.st_size) > kMaxModelFileBytes) {
    throw too_large(std::to_string(st.st_size));
  }
  // Read to EOF, but never past the limit: the file may grow after the fstat.
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(st.st_size) + 1);
  std::size_t got = 0;
  while (true) {
    if (got == bytes.size()) {
      if (bytes.size() > kMaxModelFileBytes) {
        throw too_large("more than " + std::to_string(kMaxModelFileBytes));
      }
      bytes.resize(std::min(kMaxModelFileBytes + 1, bytes.size() * 2));
    }
    const ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw refuse(std::string("read failed: ") + std::strerror(errno));
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  bytes.resize(got);
  try {
    return parse_model_bytes(bytes);
  } catch (const ModelFileError& e) {
    throw ModelFileError(name + ": " + e.what());
  }
}

void save_model_file(const ModelData& model, const std::filesystem::path& path) {
  const std::vector<std::uint8_t> bytes = serialize_model(model);
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw ModelFileError("cannot write model file " + tmp.string());
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw ModelFileError("write failed for model file " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw ModelFileError("cannot rename " + tmp.string() + " to " + path.string() + ": " +
                               ec.message());
}

}  // namespace proxbase::proxemics
