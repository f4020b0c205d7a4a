// Tests for core/image/image_io: round trips of every format, sRGB decode/encode, alpha,
// atomic writes and every bad-input case. Files are written to a ScratchDir at run time.
// nrlab-test-labels: unit
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/stats.h"
#include "core/image/color.h"
#include "core/image/image_io.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::ScratchDir;

/// A deterministic image with values in [0, 1] that vary smoothly and per channel.
Image pattern(int w, int h, int channels) {
  Image img(w, h, channels);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c)
        img.at(x, y, c) = static_cast<float>((x + 2 * y + 5 * c) % 23) / 22.f;
  return img;
}

/// File names in `dir` (non-recursive).
std::set<std::string> list_dir(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::span<const uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

/// OpenImageIO's command-line tool (package openimageio-tools, which OpenImageIO's CMake
/// package requires) creates files independently of nrlab's writer.
bool run_oiiotool(const std::string& args) {
  return std::system(("oiiotool " + args + " > /dev/null 2>&1").c_str()) == 0;
}

TEST(ImageIo, FormatFollowsExtensionCaseInsensitively) {
  EXPECT_EQ(image_format_for_path("a/b.EXR"), ImageFormat::Exr);
  EXPECT_EQ(image_format_for_path("b.hdr"), ImageFormat::Hdr);
  EXPECT_EQ(image_format_for_path("b.Png"), ImageFormat::Png);
  EXPECT_EQ(image_format_for_path("b.JPG"), ImageFormat::Jpeg);
  EXPECT_EQ(image_format_for_path("b.jpeg"), ImageFormat::Jpeg);
  EXPECT_TRUE(is_ldr(ImageFormat::Png));
  EXPECT_FALSE(is_ldr(ImageFormat::Exr));
  NR_EXPECT_THROW_MSG(image_format_for_path("dir/b.tif"), InputError,
                      "dir/b.tif: unsupported image format '.tif' (supported: .exr");
  NR_EXPECT_THROW_MSG(image_format_for_path("noext"), InputError,
                      "noext: unsupported image format");
}

TEST(ImageIo, ExrFloatRoundTripIsExactForAllChannelCounts) {
  ScratchDir dir;
  const float inf = std::numeric_limits<float>::infinity();
  for (int channels = 1; channels <= 4; ++channels) {
    Image img = pattern(7, 5, channels);
    // EXR keeps what the renderer produced, including values an LDR file cannot hold.
    img.at(0, 0, 0) = std::nanf("");
    img.at(1, 0, 0) = inf;
    img.at(2, 0, 0) = -inf;
    img.at(3, 0, 0) = -2.5f;
    img.at(4, 0, 0) = 1.2345678e30f;
    img.at(5, 0, 0) = 1e-30f;
    auto path = dir / format("f{}.exr", channels);
    write_image(path, img);
    Image back = read_image(path);
    ASSERT_EQ(back.width(), 7);
    ASSERT_EQ(back.height(), 5);
    ASSERT_EQ(back.channels(), channels);
    EXPECT_TRUE(std::isnan(back.at(0, 0, 0)));
    for (size_t i = 1; i < img.values().size(); ++i)
      EXPECT_EQ(back.values()[i], img.values()[i]) << i;
  }
}

TEST(ImageIo, ExrHalfIsWithinHalfPrecision) {
  ScratchDir dir;
  Image img = pattern(9, 4, 3);
  img.at(0, 0, 0) = 1000.25f;
  img.at(1, 0, 1) = 0.001f;
  WriteOptions options;
  options.exr_half = true;
  write_image(dir / "h.exr", img, options);
  Image back = read_image(dir / "h.exr");
  ASSERT_EQ(back.channels(), 3);
  // A half has an 11-bit significand: rounding to nearest errs by at most 2^-11 relative.
  for (size_t i = 0; i < img.values().size(); ++i)
    EXPECT_LE(std::abs(back.values()[i] - img.values()[i]),
              std::ldexp(std::abs(img.values()[i]), -11))
        << i;
}

TEST(ImageIo, HdrIsWithinRgbePrecision) {
  ScratchDir dir;
  Image img(6, 3, 3);
  const float levels[] = {1e-3f, 0.02f, 0.5f, 1.f, 3.75f, 180.f, 12345.f};
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 6; ++x)
      img.set_rgb(
          x, y, Rgb(levels[(x + y) % 7], levels[(x + 2 * y + 1) % 7], levels[(2 * x + y + 3) % 7]));
  write_image(dir / "a.hdr", img);
  Image back = read_image(dir / "a.hdr");
  ASSERT_EQ(back.channels(), 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 6; ++x) {
      Rgb a = img.rgb(x, y), b = back.rgb(x, y);
      // RGBE shares one exponent: each mantissa has 8 bits relative to the largest channel m,
      // so the error is below one unit 2^(e-8) <= m * 2^-7 (m >= 2^(e-1)).
      float unit = max_component(a) / 128.f;
      for (int c = 0; c < 3; ++c)
        EXPECT_LE(std::abs(a[c] - b[c]), unit) << x << "," << y << "," << c;
    }
}

TEST(ImageIo, HdrStoresRgbOnlyAndSanitizesWhatRgbeCannotHold) {
  ScratchDir dir;
  Image grey(2, 1, 1);
  grey.at(0, 0, 0) = 0.25f;
  grey.at(1, 0, 0) = 4.f;
  write_image(dir / "g.hdr", grey);
  Image g = read_image(dir / "g.hdr");
  ASSERT_EQ(g.channels(), 3);
  EXPECT_EQ(g.rgb(0, 0), Rgb(0.25f));  // powers of two are exact in RGBE
  EXPECT_EQ(g.rgb(1, 0), Rgb(4.f));

  Image rgba(4, 1, 4, 0.5f);
  rgba.at(0, 0, 0) = std::nanf("");
  rgba.at(1, 0, 0) = -3.f;
  rgba.at(2, 0, 0) = std::numeric_limits<float>::infinity();
  write_image(dir / "s.hdr", rgba);
  Image s = read_image(dir / "s.hdr");
  ASSERT_EQ(s.channels(), 3);  // alpha dropped
  EXPECT_EQ(s.at(0, 0, 0), 0.f);
  EXPECT_EQ(s.at(1, 0, 0), 0.f);
  EXPECT_TRUE(std::isfinite(s.at(2, 0, 0)));
  EXPECT_GT(s.at(2, 0, 0), 1e37f);
  EXPECT_EQ(s.at(3, 0, 1), 0.5f);
}

TEST(ImageIo, PngRoundTripReproducesEverySrgbLevelExactly) {
  ScratchDir dir;
  // Linear values that decode from the 256 8-bit levels survive encode + decode exactly.
  Image img(16, 16, 3);
  for (int i = 0; i < 256; ++i)
    for (int c = 0; c < 3; ++c)
      img.at(i % 16, i / 16, c) = srgb8_to_linear(static_cast<uint8_t>((i + 85 * c) % 256));
  write_image(dir / "levels.png", img);
  Image back = read_image(dir / "levels.png");
  ASSERT_EQ(back.channels(), 3);
  for (size_t i = 0; i < img.values().size(); ++i)
    EXPECT_EQ(back.values()[i], img.values()[i]) << i;
}

TEST(ImageIo, PngRoundTripIsWithinHalfAnEncodedLevel) {
  ScratchDir dir;
  Image img = pattern(13, 11, 3);
  write_image(dir / "p.png", img);
  Image back = read_image(dir / "p.png");
  for (size_t i = 0; i < img.values().size(); ++i)
    EXPECT_NEAR(linear_to_srgb(back.values()[i]), linear_to_srgb(img.values()[i]),
                0.5f / 255.f + 1e-6f);
}

TEST(ImageIo, PngStoresSrgbEncodedValues) {
  ScratchDir dir;
  Image img(4, 1, 1);
  img.at(0, 0, 0) = 0.5f;   // sRGB 0.735357 -> 187.52 -> 188
  img.at(1, 0, 0) = 0.18f;  // sRGB 0.461356 -> 117.65 -> 118
  img.at(2, 0, 0) = 0.f;
  img.at(3, 0, 0) = 1.f;
  write_image(dir / "k.png", img);
  ReadOptions raw;
  raw.ldr_encoding = LdrEncoding::Raw;
  Image stored = read_image(dir / "k.png", raw);
  ASSERT_EQ(stored.channels(), 1);
  EXPECT_EQ(stored.at(0, 0, 0), 188.f / 255.f);
  EXPECT_EQ(stored.at(1, 0, 0), 118.f / 255.f);
  EXPECT_EQ(stored.at(2, 0, 0), 0.f);
  EXPECT_EQ(stored.at(3, 0, 0), 1.f);
  // Decoding (the default) gives the linear value of the stored level.
  Image decoded = read_image(dir / "k.png");
  EXPECT_EQ(decoded.at(0, 0, 0), srgb_to_linear(188.f / 255.f));
  EXPECT_NEAR(decoded.at(0, 0, 0), 0.5f, 3e-3f);  // 0.5 within half a level's step there
  EXPECT_EQ(decoded.at(1, 0, 0), srgb_to_linear(118.f / 255.f));
}

TEST(ImageIo, PngRawModeKeepsDataValues) {
  ScratchDir dir;
  Image normals = pattern(5, 5, 3);
  normals.at(0, 0, 0) = 0.5f;
  WriteOptions raw_write;
  raw_write.ldr_encoding = LdrEncoding::Raw;
  write_image(dir / "n.png", normals, raw_write);
  ReadOptions raw_read;
  raw_read.ldr_encoding = LdrEncoding::Raw;
  Image back = read_image(dir / "n.png", raw_read);
  EXPECT_EQ(back.at(0, 0, 0), 128.f / 255.f);  // 0.5 * 255 + 0.5 rounds to 128
  for (size_t i = 0; i < normals.values().size(); ++i)
    EXPECT_NEAR(back.values()[i], normals.values()[i], 0.5f / 255.f + 1e-6f);
  // The same file read as sRGB decodes the stored value.
  EXPECT_FLOAT_EQ(read_image(dir / "n.png").at(0, 0, 0), srgb_to_linear(128.f / 255.f));
}

TEST(ImageIo, Png16BitRoundTrip) {
  ScratchDir dir;
  Image img = pattern(8, 8, 4);
  img.at(0, 0, 0) = 0.123456f;
  WriteOptions options;
  options.png_bits = 16;
  write_image(dir / "s.png", img, options);
  Image back = read_image(dir / "s.png");
  ASSERT_EQ(back.channels(), 4);
  for (size_t i = 0; i < img.values().size(); ++i) {
    bool alpha = i % 4 == 3;
    float a = alpha ? img.values()[i] : linear_to_srgb(img.values()[i]);
    float b = alpha ? back.values()[i] : linear_to_srgb(back.values()[i]);
    EXPECT_NEAR(a, b, 0.5f / 65535.f + 2e-6f) << i;
  }
}

TEST(ImageIo, Reads16BitPngWrittenByOiiotool) {
  ScratchDir dir;
  auto path = dir / "g16.png";
  if (!run_oiiotool("--pattern fill:top=0,0,0:bottom=1,1,1 4x64 3 -d uint16 -o " + path.string()))
    GTEST_SKIP() << "oiiotool not available";
  ReadOptions raw;
  raw.ldr_encoding = LdrEncoding::Raw;
  Image img = read_image(path, raw);
  ASSERT_EQ(img.channels(), 3);
  ASSERT_EQ(img.height(), 64);
  // 64 rows of a ramp: consecutive rows differ by far less than an 8-bit level would allow
  // to be represented exactly, so an 8-bit read would show values off the 1/65535 grid.
  bool off_8bit_grid = false;
  for (int y = 1; y < 64; ++y) {
    float v = img.at(0, y, 0);
    EXPECT_GT(v, img.at(0, y - 1, 0));
    EXPECT_NEAR(v * 65535.f, std::round(v * 65535.f), 1e-2f);
    if (std::abs(v * 255.f - std::round(v * 255.f)) > 1e-3f) off_8bit_grid = true;
  }
  EXPECT_TRUE(off_8bit_grid);
}

TEST(ImageIo, JpegRoundTripIsWithinJpegTolerance) {
  ScratchDir dir;
  // Ramps in red and green, a faster wave in blue.
  Image img(32, 24, 3);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x)
      img.set_rgb(x, y,
                  srgb_to_linear(Rgb(x / 31.f, y / 23.f,
                                     0.5f + 0.25f * std::sin(0.3f * static_cast<float>(x + y)))));
  write_image(dir / "j.jpg", img);
  Image back = read_image(dir / "j.jpg");
  ASSERT_EQ(back.channels(), 3);
  double sum = 0, worst = 0;
  for (size_t i = 0; i < img.values().size(); ++i) {
    double e = std::abs(linear_to_srgb(back.values()[i]) - linear_to_srgb(img.values()[i]));
    sum += e;
    worst = std::max(worst, e);
  }
  // JPEG error has no tight closed-form bound; measured here (libjpeg-turbo, quality 95, 4:4:4):
  // mean 1.18 and worst 11.2 encoded levels (the worst in blue, the high-frequency channel, as
  // the chroma tables are coarser). The bounds leave margin for other libjpeg versions.
  EXPECT_LT(sum / static_cast<double>(img.values().size()), 2.0 / 255.0);
  EXPECT_LT(worst, 16.0 / 255.0);

  // A flat grey block has only a DC coefficient, quantized finely enough to be exact; the
  // value checks the sRGB decode of JPEG data.
  Image grey(16, 16, 1, 0.18f);
  write_image(dir / "grey.jpeg", grey);
  Image g = read_image(dir / "grey.jpeg");
  ASSERT_EQ(g.channels(), 1);
  EXPECT_EQ(g.at(7, 7, 0), srgb8_to_linear(118));
}

TEST(ImageIo, PngKeepsStraightAlpha) {
  ScratchDir dir;
  Image img = pattern(6, 4, 4);
  img.at(0, 0, 3) = 0.f;  // colour under zero alpha must survive (no premultiplication)
  img.at(0, 0, 0) = 0.75f;
  img.at(1, 0, 3) = 0.5f;
  img.at(2, 0, 3) = 1.f;
  write_image(dir / "a.png", img);
  Image back = read_image(dir / "a.png");
  ASSERT_EQ(back.channels(), 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x) {
      // Alpha is stored linearly: exactly the rounded 8-bit level.
      EXPECT_EQ(back.at(x, y, 3), std::round(img.at(x, y, 3) * 255.f) / 255.f);
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(linear_to_srgb(back.at(x, y, c)), linear_to_srgb(img.at(x, y, c)),
                    0.5f / 255.f + 1e-6f);
    }
  EXPECT_EQ(back.at(0, 0, 3), 0.f);
  EXPECT_NEAR(back.at(0, 0, 0), 0.75f, 3e-3f);
}

TEST(ImageIo, JpegDropsAlphaAndExrKeepsIt) {
  ScratchDir dir;
  Image img = pattern(8, 8, 4);
  write_image(dir / "a.jpg", img);
  EXPECT_EQ(read_image(dir / "a.jpg").channels(), 3);
  write_image(dir / "a.exr", img);
  Image exr = read_image(dir / "a.exr");
  ASSERT_EQ(exr.channels(), 4);
  EXPECT_EQ(exr.values(), img.values());
}

TEST(ImageIo, TwoChannelImagesBecomeRgbInLdrFiles) {
  ScratchDir dir;
  Image uv = pattern(4, 4, 2);
  write_image(dir / "uv.png", uv, WriteOptions{LdrEncoding::Raw});
  Image back = read_image(dir / "uv.png", ReadOptions{LdrEncoding::Raw});
  ASSERT_EQ(back.channels(), 3);
  EXPECT_NEAR(back.at(1, 2, 1), uv.at(1, 2, 1), 0.5f / 255.f + 1e-6f);
  EXPECT_EQ(back.at(1, 2, 2), 0.f);
  write_image(dir / "uv.exr", uv);
  EXPECT_EQ(read_image(dir / "uv.exr").values(), uv.values());
}

TEST(ImageIo, GreyAlphaPngIsReadAsRgba) {
  ScratchDir dir;
  auto path = dir / "ga.png";
  if (!run_oiiotool("--pattern constant:color=0.5,0.25 4x4 2 --chnames Y,A -d uint8 -o " +
                    path.string()))
    GTEST_SKIP() << "oiiotool not available";
  Image img = read_image(path);
  ASSERT_EQ(img.channels(), 4);
  EXPECT_EQ(img.at(2, 2, 0), img.at(2, 2, 1));
  EXPECT_EQ(img.at(2, 2, 0), img.at(2, 2, 2));
  EXPECT_EQ(img.at(2, 2, 3), 64.f / 255.f);
}

TEST(ImageIo, ExrDataWindowIsPlacedInTheDisplayWindow) {
  ScratchDir dir;
  auto path = dir / "dw.exr";
  if (!run_oiiotool(
          "--pattern constant:color=0.25,0.5,1 8x6 3 --origin +3+2 --fullsize 16x12+0+0 -o " +
          path.string()))
    GTEST_SKIP() << "oiiotool not available";
  Image img = read_image(path);
  ASSERT_EQ(img.width(), 16);
  ASSERT_EQ(img.height(), 12);
  EXPECT_EQ(img.rgb(3, 2), Rgb(0.25f, 0.5f, 1.f));
  EXPECT_EQ(img.rgb(10, 7), Rgb(0.25f, 0.5f, 1.f));
  EXPECT_EQ(img.rgb(2, 2), Rgb(0.f));
  EXPECT_EQ(img.rgb(11, 7), Rgb(0.f));
  EXPECT_EQ(img.rgb(3, 8), Rgb(0.f));
}

TEST(ImageIo, NonFiniteValuesAreMappedSafelyInLdrFiles) {
  ScratchDir dir;
  Image img(6, 1, 1);
  const float inf = std::numeric_limits<float>::infinity();
  const float values[] = {std::nanf(""), inf, -inf, -1.f, 2.f, 0.5f};
  for (int x = 0; x < 6; ++x) img.at(x, 0, 0) = values[x];
  std::vector<std::string> warnings;
  set_log_sink([&](LogLevel level, std::string_view message) {
    if (level == LogLevel::Warn) warnings.emplace_back(message);
  });
  Counter& mapped = counter("image.nonfinite_values_mapped");
  const int64_t before = mapped.value();
  for (const char* name : {"nf.png", "nf.jpg"}) {
    write_image(dir / name, img);
    Image back = read_image(dir / name, ReadOptions{LdrEncoding::Raw});
    // NaN -> 0, +Inf -> 1, -Inf -> 0, negatives -> 0, above 1 -> 1 (JPEG: within its error).
    const float expected[] = {0.f, 1.f, 0.f, 0.f, 1.f, 188.f / 255.f};
    for (int x = 0; x < 6; ++x)
      EXPECT_NEAR(back.at(x, 0, 0), expected[x], 12.f / 255.f) << name << " " << x;
  }
  set_log_sink({});
  // Each write reports its 3 non-finite values.
  EXPECT_EQ(mapped.value() - before, 6);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("nf.png: 3 NaN/Inf values written as 0 (NaN, -Inf) or 1 (+Inf)"),
            std::string::npos)
      << warnings[0];
  Image png = read_image(dir / "nf.png", ReadOptions{LdrEncoding::Raw});
  EXPECT_EQ(png.at(0, 0, 0), 0.f);
  EXPECT_EQ(png.at(1, 0, 0), 1.f);
  EXPECT_EQ(png.at(2, 0, 0), 0.f);
}

TEST(ImageIo, WritesAreAtomic) {
  ScratchDir dir;
  Image img = pattern(4, 4, 3);
  // The folder is created; afterwards only the final file is there, also after an overwrite.
  for (const char* name : {"a.exr", "a.hdr", "a.png", "a.jpg"}) {
    auto sub = dir / (std::string("out_") + name + "_dir");
    write_image(sub / name, img);
    write_image(sub / name, img);
    EXPECT_EQ(list_dir(sub), std::set<std::string>{name});
  }
  // A failed rename (the final name is a folder) is an InputError naming the file and leaves
  // no temporary file behind.
  auto blocked = dir / "blocked";
  fs::create_directories(blocked / "x.png");
  NR_EXPECT_THROW_MSG(write_image(blocked / "x.png", img), InputError,
                      (blocked / "x.png").string());
  EXPECT_EQ(list_dir(blocked), std::set<std::string>{"x.png"});
  EXPECT_TRUE(fs::is_directory(blocked / "x.png"));
}

/// A PNG signature, an IHDR chunk of the given size (CRC computed here) and IEND: no pixels.
std::string png_header(uint32_t width, uint32_t height) {
  auto be32 = [](uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                       static_cast<char>(v >> 8), static_cast<char>(v)};
  };
  std::string chunk = "IHDR" + be32(width) + be32(height) + std::string{8, 2, 0, 0, 0};
  uint32_t crc = 0xFFFFFFFFu;  // CRC-32 (ISO 3309), as the PNG specification defines it
  for (char ch : chunk) {
    crc ^= static_cast<uint8_t>(ch);
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  const std::string iend = be32(0) + "IEND" + be32(0xAE426082u);  // IEND's fixed CRC
  return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + chunk + be32(crc ^ 0xFFFFFFFFu) + iend;
}

TEST(ImageIo, BadInputsAreInputErrorsNamingTheFile) {
  ScratchDir dir;
  Image img = pattern(64, 64, 3);
  write_image(dir / "good.png", img);
  const std::string good = read_file(dir / "good.png");

  auto missing = dir / "missing.png";
  NR_EXPECT_THROW_MSG(read_image(missing), InputError, missing.string() + ": image not found");

  auto tif = dir / "x.tif";
  write_bytes(tif, good);
  NR_EXPECT_THROW_MSG(read_image(tif), InputError, tif.string() + ": unsupported image format");
  NR_EXPECT_THROW_MSG(write_image(tif, img), InputError,
                      tif.string() + ": unsupported image format");

  auto truncated = dir / "truncated.png";
  write_bytes(truncated, good.substr(0, good.size() / 2));
  NR_EXPECT_THROW_MSG(read_image(truncated), InputError,
                      truncated.string() + ": truncated PNG: chunk 'IDAT' at byte");

  for (const char* name : {"t.jpg", "t.exr"}) {
    write_image(dir / name, img);
    const std::string bytes = read_file(dir / name);
    auto cut = dir / (std::string("truncated_") + name);
    write_bytes(cut, bytes.substr(0, bytes.size() / 2));
    NR_EXPECT_THROW_MSG(read_image(cut), InputError, cut.string() + ": ");
  }

  auto random = dir / "random.exr";
  std::string noise;
  uint32_t state = 12345;
  for (int i = 0; i < 4096; ++i) {
    state = state * 1664525u + 1013904223u;  // fixed LCG: the same bytes every run
    noise.push_back(static_cast<char>(state >> 24));
  }
  write_bytes(random, noise);
  NR_EXPECT_THROW_MSG(read_image(random), InputError, random.string() + ": cannot read image");

  auto png_as_exr = dir / "png_data.exr";
  write_bytes(png_as_exr, good);
  NR_EXPECT_THROW_MSG(read_image(png_as_exr), InputError,
                      png_as_exr.string() + ": cannot read image");

  auto empty = dir / "empty.png";
  write_bytes(empty, "");
  NR_EXPECT_THROW_MSG(read_image(empty), InputError, empty.string() + ": cannot read image");

  auto zero = dir / "zero.png";
  write_bytes(zero, png_header(0, 16));
  NR_EXPECT_THROW_MSG(read_image(zero), InputError,
                      zero.string() + ": cannot read image: PNG read error: Invalid IHDR data");

  auto out = dir / "empty_out.exr";
  NR_EXPECT_THROW_MSG(write_image(out, Image()), InputError,
                      out.string() + ": cannot write an empty image");
  NR_EXPECT_THROW_MSG(write_image(dir / "e.png", Image(0, 5, 3)), InputError,
                      "e.png: cannot write an empty image (0x5)");
  EXPECT_FALSE(fs::exists(out));
}

TEST(ImageIo, ReadsEncodedImagesFromMemory) {
  ScratchDir dir;
  Image img = pattern(10, 6, 4);
  write_image(dir / "m.png", img);
  write_image(dir / "m.jpg", img);
  write_image(dir / "m.exr", img);
  write_image(dir / "m.hdr", img);
  for (const char* name : {"m.png", "m.jpg", "m.exr", "m.hdr"}) {
    std::string bytes = read_file(dir / name);
    Image from_memory = read_image_from_memory(as_bytes(bytes), name);
    Image from_file = read_image(dir / name);
    EXPECT_EQ(from_memory.values(), from_file.values()) << name;
    EXPECT_EQ(from_memory.channels(), from_file.channels()) << name;
  }
  // Raw mode applies to memory data too.
  std::string png = read_file(dir / "m.png");
  EXPECT_EQ(read_image_from_memory(as_bytes(png), "buf", ReadOptions{LdrEncoding::Raw}).values(),
            read_image(dir / "m.png", ReadOptions{LdrEncoding::Raw}).values());

  NR_EXPECT_THROW_MSG(
      read_image_from_memory(as_bytes("not an image at all"), "scene.gltf: image 2"), InputError,
      "scene.gltf: image 2: image data is not PNG, JPEG, EXR or HDR");
  NR_EXPECT_THROW_MSG(read_image_from_memory({}, "scene.gltf: image 3"), InputError,
                      "scene.gltf: image 3: image data is empty");
  std::string big = read_file((write_image(dir / "big.png", pattern(64, 64, 3)), dir / "big.png"));
  std::string half = big.substr(0, big.size() / 2);
  NR_EXPECT_THROW_MSG(read_image_from_memory(as_bytes(half), "scene.gltf: image 4"), InputError,
                      "scene.gltf: image 4: ");
}

}  // namespace
}  // namespace nrlab
