// Model file v1: round trip and every refusal case named in model_file.hpp.
#include "proxbase/proxemics/model_file.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <limits>
#include <filesystem>
#include <future>
#include <string>

namespace pp = proxbase::proxemics;

namespace {

pp::ModelData small_model() {
  pp::ModelData m;
  m.model_version_id = 7;
  for (int i = 0; i < pp::kFeatureCount; ++i) {
    m.feature_mean[i] = 0.1f * static_cast<float>(i);
    m.feature_std[i] = 1.0f + static_cast<float>(i);
  }
  m.sg_window = 31;
  m.sg_order = 2;
  m.score_mode = pp::ScoreMode::kArgmax;
  m.tau_default = 42.5f;
  const int dims[] = {pp::kFeatureCount, 8, pp::kScoreClasses};
  for (int k = 0; k < 2; ++k) {
    pp::LayerData l;
    l.in = dims[k];
    l.out = dims[k + 1];
    l.activation = k == 1 ? pp::Activation::kIdentity : pp::Activation::kRelu;
    for (int i = 0; i < l.in * l.out; ++i) l.weight.push_back(0.001f * static_cast<float>(i % 97) - 0.03f);
    for (int i = 0; i < l.out; ++i) l.bias.push_back(0.01f * static_cast<float>(i));
    m.layers.push_back(l);
  }
  return m;
}

std::string error_of(const std::vector<std::uint8_t>& bytes) {
  try {
    pp::parse_model_bytes(bytes);
  } catch (const pp::ModelFileError& e) {
    return e.what();
  }
  return "";
}

std::string error_of_file(const std::filesystem::path& path) {
  try {
    pp::load_model_file(path);
  } catch (const pp::ModelFileError& e) {
    return e.what();
  }
  return "";
}

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("proxbase_model_file_test_" + std::to_string(getpid()) + "_" + name);
}

void fix_crc(std::vector<std::uint8_t>& b) {
  const std::uint32_t c = pp::crc32(b.data(), b.size() - 4);
  std::memcpy(b.data() + b.size() - 4, &c, 4);
}

}  // namespace

TEST(ModelFile, crc32_matches_the_standard_check_value) {
  const char* s = "123456789";
  EXPECT_EQ(pp::crc32(reinterpret_cast<const std::uint8_t*>(s), 9), 0xCBF43926u);
}

TEST(ModelFile, round_trip_through_a_file_preserves_everything) {
  const pp::ModelData m = small_model();
  const auto path = std::filesystem::temp_directory_path() / "proxbase_model_file_test.pxbm";
  pp::save_model_file(m, path);
  const pp::ModelData r = pp::load_model_file(path);
  std::filesystem::remove(path);
  EXPECT_EQ(r.model_version_id, 7u);
  EXPECT_EQ(r.feature_mean, m.feature_mean);
  EXPECT_EQ(r.feature_std, m.feature_std);
  EXPECT_EQ(r.sg_window, 31);
  EXPECT_EQ(r.sg_order, 2);
  EXPECT_EQ(r.score_mode, pp::ScoreMode::kArgmax);
  EXPECT_EQ(r.tau_default, 42.5f);
  ASSERT_EQ(r.layers.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(r.layers[k].in, m.layers[k].in);
    EXPECT_EQ(r.layers[k].out, m.layers[k].out);
    EXPECT_EQ(r.layers[k].activation, m.layers[k].activation);
    EXPECT_EQ(r.layers[k].weight, m.layers[k].weight);
    EXPECT_EQ(r.layers[k].bias, m.layers[k].bias);
  }
}

TEST(ModelFile, truncated_file_is_refused_as_truncated) {
  const auto bytes = pp::serialize_model(small_model());
  for (std::size_t keep : {std::size_t{0}, std::size_t{6}, std::size_t{40}, bytes.size() / 2, bytes.size() - 1}) {
    std::vector<std::uint8_t> b(bytes.begin(), bytes.begin() + static_cast<long>(keep));
    EXPECT_NE(error_of(b).find("truncated"), std::string::npos) << keep << ": " << error_of(b);
  }
}

TEST(ModelFile, corrupted_weight_byte_is_refused_by_the_crc) {
  auto b = pp::serialize_model(small_model());
  b[b.size() / 2] ^= 0x10;
  EXPECT_NE(error_of(b).find("CRC mismatch"), std::string::npos) << error_of(b);
}

TEST(ModelFile, bad_magic_is_refused) {
  auto b = pp::serialize_model(small_model());
  b[0] = 'X';
  EXPECT_NE(error_of(b).find("bad magic"), std::string::npos) << error_of(b);
}

TEST(ModelFile, wrong_version_is_refused_even_with_a_valid_crc) {
  auto b = pp::serialize_model(small_model());
  const std::uint32_t v = 3;
  std::memcpy(b.data() + 4, &v, 4);
  fix_crc(b);
  EXPECT_NE(error_of(b).find("unsupported model file version 3"), std::string::npos) << error_of(b);
  EXPECT_NE(error_of(b).find("versions 1 to 2"), std::string::npos) << error_of(b);
}

TEST(ModelFile, a_model_without_a_bearing_correction_is_written_as_version_1) {
  const auto b = pp::serialize_model(small_model());
  std::uint32_t v = 0;
  std::memcpy(&v, b.data() + 4, 4);
  EXPECT_EQ(v, 1u);  // a general model's file is what it was before v2
}

TEST(ModelFile, a_bearing_correction_round_trips_as_version_2) {
  pp::ModelData m = small_model();
  for (int k = 0; k < pp::kBearingCorrectionKnots; ++k) m.bearing_correction_m.push_back(0.01f * static_cast<float>(k % 7) - 0.03f);
  const auto b = pp::serialize_model(m);
  std::uint32_t v = 0;
  std::memcpy(&v, b.data() + 4, 4);
  EXPECT_EQ(v, 2u);
  const auto back = pp::parse_model_bytes(b);
  EXPECT_EQ(back.bearing_correction_m, m.bearing_correction_m);
  auto cut = b;
  cut.resize(cut.size() - 12);
  EXPECT_NE(error_of(cut).find("truncated"), std::string::npos) << error_of(cut);
}

TEST(ModelFile, a_bearing_correction_of_the_wrong_size_or_beyond_a_metre_is_refused) {
  pp::ModelData m = small_model();
  m.bearing_correction_m.assign(10, 0.0f);
  EXPECT_THROW(pp::serialize_model(m), pp::ModelFileError);
  m.bearing_correction_m.assign(pp::kBearingCorrectionKnots, 0.0f);
  m.bearing_correction_m[3] = 1.5f;
  EXPECT_THROW(pp::serialize_model(m), pp::ModelFileError);
  m.bearing_correction_m[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(pp::serialize_model(m), pp::ModelFileError);
}

TEST(ModelFile, wrong_shape_is_refused_even_with_a_valid_crc) {
  // Output layer of 100 classes instead of 101.
  pp::ModelData m = small_model();
  EXPECT_THROW(pp::serialize_model([&] {
                 auto x = m;
                 x.layers[1].out = 100;
                 return x;
               }()),
               pp::ModelFileError);
  // Patch a valid file's first layer to claim 13 inputs and 8*13 weights: same byte count for
  // the header walk would differ, so build it by serialising a 13-input model by hand.
  auto b = pp::serialize_model(m);
  const std::size_t first_layer = 4 + 12 + 4 * 28 + 16;
  std::uint32_t in = 0;
  std::memcpy(&in, b.data() + first_layer, 4);
  ASSERT_EQ(in, 14u);
  // 14x8 -> 8x14 keeps the byte count but breaks the chain (in 8 != 14 features).
  const std::uint32_t eight = 8, fourteen = 14;
  std::memcpy(b.data() + first_layer, &eight, 4);
  std::memcpy(b.data() + first_layer + 4, &fourteen, 4);
  fix_crc(b);
  EXPECT_NE(error_of(b).find("wrong shape"), std::string::npos) << error_of(b);
}

TEST(ModelFile, missing_file_names_the_path) {
  try {
    pp::load_model_file("/nonexistent/dir/model.pxbm");
    FAIL();
  } catch (const pp::ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/model.pxbm"), std::string::npos);
  }
}

TEST(ModelFile, refuses_a_fifo_without_blocking) {
  const auto path = temp_path("fifo");
  std::filesystem::remove(path);
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0) << std::strerror(errno);
  // No writer ever opens the FIFO: a blocking open() would never return.
  auto error = std::async(std::launch::async, [&] { return error_of_file(path); });
  if (error.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    ADD_FAILURE() << "load_model_file blocked on a FIFO";
    // A writer lets the blocked open() return, so the test ends.
    const int fd = ::open(path.c_str(), O_WRONLY);
    if (fd >= 0) ::close(fd);
  }
  const std::string e = error.get();
  std::filesystem::remove(path);
  EXPECT_NE(e.find("is a FIFO, not a regular file"), std::string::npos) << e;
  EXPECT_NE(e.find(path.string()), std::string::npos) << e;
}

TEST(ModelFile, refuses_a_character_device_such_as_dev_zero_without_reading_it) {
  // Before the fix this read /dev/zero until std::bad_alloc.
  const std::string e = error_of_file("/dev/zero");
  EXPECT_NE(e.find("/dev/zero"), std::string::npos) << e;
  EXPECT_NE(e.find("is a character device, not a regular file"), std::string::npos) << e;
}

TEST(ModelFile, refuses_a_directory) {
  const std::string e = error_of_file(std::filesystem::temp_directory_path());
  EXPECT_NE(e.find("is a directory, not a regular file"), std::string::npos) << e;
}

TEST(ModelFile, refuses_a_file_larger_than_the_size_limit_before_reading_it) {
  const auto path = temp_path("large.pxbm");
  {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ASSERT_GE(fd, 0) << std::strerror(errno);
    // Sparse: one byte over the limit costs no disk space.
    ASSERT_EQ(::ftruncate(fd, static_cast<off_t>(pp::kMaxModelFileBytes) + 1), 0);
    ::close(fd);
  }
  const std::string e = error_of_file(path);
  std::filesystem::remove(path);
  EXPECT_NE(e.find(path.string()), std::string::npos) << e;
  EXPECT_NE(e.find(std::to_string(pp::kMaxModelFileBytes + 1) + " bytes is larger than the limit"),
            std::string::npos)
      << e;
}

TEST(ModelFile, parses_the_same_bytes_from_memory_as_from_a_file) {
  const auto bytes = pp::serialize_model(small_model());
  const pp::ModelData m = pp::parse_model_bytes(std::span<const std::uint8_t>(bytes));
  EXPECT_EQ(m.model_version_id, 7u);
  EXPECT_EQ(m.layers.back().bias, small_model().layers.back().bias);
}
