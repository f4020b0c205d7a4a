#include "core/image/image_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "core/base/strings.h"
#include "core/image/color.h"

namespace nrlab {

namespace {

/// OpenImageIO's plugin name for each format.
const char* oiio_format_name(ImageFormat format) {
  switch (format) {
    case ImageFormat::Exr:
      return "openexr";
    case ImageFormat::Hdr:
      return "hdr";
    case ImageFormat::Png:
      return "png";
    case ImageFormat::Jpeg:
      return "jpeg";
  }
  return "";
}

/// OpenImageIO keeps its own thread pool: size it with nrlab's thread setting so that image
/// I/O and nrlab's parallel loops never oversubscribe the cores.
void ensure_oiio_threads() {
  static std::once_flag once;
  std::call_once(once, [] {
    add_thread_count_hook("OpenImageIO", [](int n) {
      OIIO::attribute("threads", n);
      OIIO::attribute("exr_threads", n);
    });
  });
}

/// The pending error of `io` (or OpenImageIO's global error), on one line. Both are always
/// retrieved, so no stale message is reported by a later call or at exit.
template <class IO>
std::string take_error(const IO* io) {
  std::string message = io ? io->geterror() : std::string();
  std::string global = OIIO::geterror();
  if (message.empty()) message = global;
  std::string one_line;
  for (const std::string& part : split(message, '\n')) {
    std::string_view t = trim(part);
    if (t.empty()) continue;
    if (!one_line.empty()) one_line += "; ";
    one_line += t;
  }
  return one_line.empty() ? "unknown OpenImageIO error" : one_line;
}

/// The format of encoded data from its first bytes, or nullopt.
std::optional<ImageFormat> format_from_signature(std::span<const uint8_t> b) {
  auto starts_with = [&](std::initializer_list<uint8_t> sig) {
    return b.size() >= sig.size() && std::equal(sig.begin(), sig.end(), b.begin());
  };
  if (starts_with({0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A})) return ImageFormat::Png;
  if (starts_with({0xFF, 0xD8, 0xFF})) return ImageFormat::Jpeg;
  if (starts_with({0x76, 0x2F, 0x31, 0x01})) return ImageFormat::Exr;
  if (starts_with({'#', '?'})) return ImageFormat::Hdr;  // "#?RADIANCE" or "#?RGBE"
  return std::nullopt;
}

/// Throws InputError unless `b` is a PNG whose chunks are complete up to IEND. Checked before
/// OpenImageIO sees the data: when libpng reads past the end, OpenImageIO 2.4 leaks its error
/// message (PNGInput::PngReadCallback fetches it, then libpng longjmps over its destructor),
/// and the message here says what is wrong.
void check_png_chunks(std::span<const uint8_t> b, const std::string& name) {
  constexpr size_t kSignature = 8, kChunkOverhead = 12;  // length, type, CRC
  if (format_from_signature(b) != ImageFormat::Png)
    throw InputError(name, "cannot read image: not a PNG file (no PNG signature)");
  size_t offset = kSignature;
  while (offset + kChunkOverhead <= b.size()) {
    const uint8_t* p = b.data() + offset;
    const size_t length = (size_t{p[0]} << 24) | (size_t{p[1]} << 16) | (size_t{p[2]} << 8) | p[3];
    std::string type(reinterpret_cast<const char*>(p + 4), 4);
    for (char& ch : type)  // corrupt data must not put control bytes into the message
      if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '?';
    if (length > b.size() - offset - kChunkOverhead)
      throw InputError(name, format("truncated PNG: chunk '{}' at byte {} needs {} bytes, the data "
                                    "ends at byte {}",
                                    type, offset, length + kChunkOverhead, b.size()));
    if (type == "IEND") return;
    offset += kChunkOverhead + length;
  }
  throw InputError(name, format("truncated PNG: no IEND chunk in {} bytes", b.size()));
}

/// Reads subimage 0 of `name` (a file, or the data behind `proxy`) as linear floats.
Image read_impl(const std::string& name, ImageFormat file_format, OIIO::Filesystem::IOProxy* proxy,
                const ReadOptions& options) {
  ensure_oiio_threads();
  // Open with the reader of the expected format only: OpenImageIO would otherwise try every
  // reader, and a PNG named .exr would be read with the wrong colour space.
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::create(oiio_format_name(file_format));
  if (!in)
    throw InputError(name, str_cat("no OpenImageIO reader for ", to_string(file_format), ": ",
                                   take_error<OIIO::ImageInput>(nullptr)));
  if (proxy && !in->set_ioproxy(proxy))
    throw InputError(name, "cannot read from memory: " + take_error(in.get()));
  OIIO::ImageSpec config;
  // Keep alpha as stored: by default OpenImageIO premultiplies PNG colours on read, which loses
  // the colour of transparent texels (glTF textures are straight alpha).
  config.attribute("oiio:UnassociatedAlpha", 1);
  OIIO::ImageSpec spec;
  if (!in->open(name, spec, config))
    throw InputError(name, "cannot read image: " + take_error(in.get()));

  // Check what nrlab can represent.
  if (spec.deep) throw InputError(name, "deep images are not supported");
  if (spec.width <= 0 || spec.height <= 0)
    throw InputError(name, format("image has zero size ({}x{})", spec.width, spec.height));
  if (spec.depth > 1) throw InputError(name, "volume images are not supported");
  const int n_channels = spec.nchannels;
  if (n_channels < 1 || n_channels > 4)
    throw InputError(name, format("image has {} channels ({}); nrlab images have 1 to 4",
                                  n_channels, join(spec.channelnames, ", ")));

  // Read all values, decoding sRGB colour channels (never alpha) when asked.
  const bool decode = is_ldr(file_format) && options.ldr_encoding == LdrEncoding::Srgb;
  const int alpha = spec.alpha_channel;
  const size_t n_values = spec.image_pixels() * static_cast<size_t>(n_channels);
  std::vector<float> values(n_values);
  auto read_error = [&] {
    return InputError(name, "corrupt or truncated image data: " + take_error(in.get()));
  };
  if (spec.format == OIIO::TypeDesc::UINT8) {
    // 8-bit data: decode through the exact 256-entry table.
    std::vector<uint8_t> bytes(n_values);
    if (!in->read_image(0, 0, 0, n_channels, OIIO::TypeDesc::UINT8, bytes.data()))
      throw read_error();
    for (size_t i = 0; i < n_values; ++i) {
      bool colour = static_cast<int>(i % static_cast<size_t>(n_channels)) != alpha;
      values[i] =
          decode && colour ? srgb8_to_linear(bytes[i]) : static_cast<float>(bytes[i]) / 255.f;
    }
  } else {
    // 16-bit, half and float data: OpenImageIO normalizes integers to [0, 1].
    if (!in->read_image(0, 0, 0, n_channels, OIIO::TypeDesc::FLOAT, values.data()))
      throw read_error();
    if (decode)
      for (size_t i = 0; i < n_values; ++i)
        if (static_cast<int>(i % static_cast<size_t>(n_channels)) != alpha)
          values[i] = srgb_to_linear(values[i]);
  }
  if (in->has_error()) throw read_error();
  in->close();

  // Place the data window into the display window (only EXR has distinct windows).
  int width = spec.width, height = spec.height, offset_x = 0, offset_y = 0;
  if (file_format == ImageFormat::Exr && spec.full_width > 0 && spec.full_height > 0) {
    width = spec.full_width;
    height = spec.full_height;
    offset_x = spec.x - spec.full_x;
    offset_y = spec.y - spec.full_y;
  }
  // Grey + alpha becomes RGBA: in an Image, alpha is always the fourth channel.
  const bool grey_alpha = n_channels == 2 && alpha == 1;
  const int out_channels = grey_alpha ? 4 : n_channels;
  Image image(width, height, out_channels, 0.f);
  for (int y = 0; y < spec.height; ++y) {
    int dy = y + offset_y;
    if (dy < 0 || dy >= height) continue;
    for (int x = 0; x < spec.width; ++x) {
      int dx = x + offset_x;
      if (dx < 0 || dx >= width) continue;
      const float* p = &values[(static_cast<size_t>(y) * static_cast<size_t>(spec.width) +
                                static_cast<size_t>(x)) *
                               static_cast<size_t>(n_channels)];
      if (grey_alpha) {
        for (int c = 0; c < 3; ++c) image.at(dx, dy, c) = p[0];
        image.at(dx, dy, 3) = p[1];
      } else {
        for (int c = 0; c < n_channels; ++c) image.at(dx, dy, c) = p[c];
      }
    }
  }
  return image;
}

/// Reads PNG data held in memory, after checking its chunks.
Image read_png(std::span<const uint8_t> bytes, const std::string& name,
               const ReadOptions& options) {
  check_png_chunks(bytes, name);
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  return read_impl(name, ImageFormat::Png, &reader, options);
}

std::span<const uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

/// A value clamped to [0, 1] with NaN as 0 (what an LDR file can hold).
float to_unit(float v) {
  return v > 0.f ? std::min(v, 1.f) : 0.f;
}

/// Pixels and spec ready for OpenImageIO's write_image.
struct EncodedImage {
  OIIO::ImageSpec spec;
  OIIO::TypeDesc type;
  std::vector<unsigned char> data;
  int64_t n_nonfinite = 0;  ///< NaN/Inf values that the format cannot hold and were mapped
};

/// Names the channels of `spec` and marks alpha (channel 3 of 4).
void name_channels(OIIO::ImageSpec& spec) {
  static const char* const kNames[4][4] = {
      {"Y"}, {"R", "G"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
  spec.channelnames.clear();
  for (int c = 0; c < spec.nchannels; ++c)
    spec.channelnames.emplace_back(kNames[spec.nchannels - 1][c]);
  spec.alpha_channel = spec.nchannels == 4 ? 3 : -1;
}

/// Converts `image` to the channels and sample type stored in `file_format`.
EncodedImage encode(const Image& image, ImageFormat file_format, const WriteOptions& options) {
  EncodedImage e;
  const int w = image.width(), h = image.height();
  // Channels the format can store.
  int channels = image.channels();
  if (file_format == ImageFormat::Hdr) channels = 3;
  if ((file_format == ImageFormat::Png || file_format == ImageFormat::Jpeg) && channels == 2)
    channels = 3;
  if (file_format == ImageFormat::Jpeg && channels == 4) channels = 3;
  const Image converted = channels == image.channels() ? Image() : image.with_channels(channels);
  const Image& src = channels == image.channels() ? image : converted;
  const std::vector<float>& v = src.values();
  if (file_format != ImageFormat::Exr)
    e.n_nonfinite = std::count_if(v.begin(), v.end(), [](float x) { return !std::isfinite(x); });

  if (file_format == ImageFormat::Exr || file_format == ImageFormat::Hdr) {
    e.spec = OIIO::ImageSpec(w, h, channels,
                             file_format == ImageFormat::Exr && options.exr_half
                                 ? OIIO::TypeDesc::HALF
                                 : OIIO::TypeDesc::FLOAT);
    e.type = OIIO::TypeDesc::FLOAT;
    e.data.resize(v.size() * sizeof(float));
    if (file_format == ImageFormat::Exr) {
      std::memcpy(e.data.data(), v.data(), e.data.size());
    } else {
      // RGBE has a shared 8-bit exponent and no sign: NaN and negatives become 0; 1e38 keeps
      // the exponent byte in range (FLT_MAX would overflow it).
      std::vector<float> rgbe(v.size());
      for (size_t i = 0; i < v.size(); ++i) rgbe[i] = v[i] > 0.f ? std::min(v[i], 1e38f) : 0.f;
      std::memcpy(e.data.data(), rgbe.data(), e.data.size());
    }
    name_channels(e.spec);
    return e;
  }

  // PNG and JPEG: encode and quantize here, so rounding and NaN handling are nrlab's own.
  const bool srgb = options.ldr_encoding == LdrEncoding::Srgb;
  const bool sixteen = file_format == ImageFormat::Png && options.png_bits == 16;
  e.type = sixteen ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8;
  e.spec = OIIO::ImageSpec(w, h, channels, e.type);
  name_channels(e.spec);
  const int alpha = e.spec.alpha_channel;
  e.data.resize(v.size() * e.type.size());
  for (size_t i = 0; i < v.size(); ++i) {
    bool colour = static_cast<int>(i % static_cast<size_t>(channels)) != alpha;
    float unit = srgb && colour ? linear_to_srgb(to_unit(v[i])) : to_unit(v[i]);
    if (sixteen) {
      auto q = static_cast<uint16_t>(unit * 65535.f + 0.5f);
      std::memcpy(&e.data[2 * i], &q, 2);
    } else {
      e.data[i] =
          srgb && colour ? linear_to_srgb8(v[i]) : static_cast<uint8_t>(unit * 255.f + 0.5f);
    }
  }
  // The values are straight alpha: tell the writer not to un-premultiply them.
  e.spec.attribute("oiio:UnassociatedAlpha", 1);
  if (srgb) e.spec.attribute("oiio:ColorSpace", "sRGB");
  if (file_format == ImageFormat::Jpeg) {
    e.spec.attribute("Compression", format("jpeg:{}", options.jpeg_quality));
    e.spec.attribute("jpeg:subsampling", "4:4:4");
  }
  return e;
}

}  // namespace

std::string_view to_string(ImageFormat format) {
  switch (format) {
    case ImageFormat::Exr:
      return "exr";
    case ImageFormat::Hdr:
      return "hdr";
    case ImageFormat::Png:
      return "png";
    case ImageFormat::Jpeg:
      return "jpeg";
  }
  return "?";
}

std::string_view to_string(LdrEncoding encoding) {
  return encoding == LdrEncoding::Srgb ? "srgb" : "raw";
}

bool is_ldr(ImageFormat format) {
  return format == ImageFormat::Png || format == ImageFormat::Jpeg;
}

ImageFormat image_format_for_path(const std::filesystem::path& path) {
  const std::string ext = to_lower(path.extension().string());
  if (ext == ".exr") return ImageFormat::Exr;
  if (ext == ".hdr") return ImageFormat::Hdr;
  if (ext == ".png") return ImageFormat::Png;
  if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::Jpeg;
  throw InputError(
      path.string(),
      format("unsupported image format '{}' (supported: .exr, .hdr, .png, .jpg, .jpeg)",
             ext.empty() ? std::string("no extension") : ext));
}

std::string ReadOptions::to_string() const {
  return format("ReadOptions(ldr_encoding={})", nrlab::to_string(ldr_encoding));
}

std::string WriteOptions::to_string() const {
  return format("WriteOptions(ldr_encoding={}, exr_half={}, png_bits={}, jpeg_quality={})",
                nrlab::to_string(ldr_encoding), exr_half, png_bits, jpeg_quality);
}

Image read_image(const std::filesystem::path& path, const ReadOptions& options) {
  const ImageFormat file_format = image_format_for_path(path);
  require_file(path, "image");
  if (file_format == ImageFormat::Png) {
    // PNG goes through memory, so that its chunks are checked first (see check_png_chunks).
    const std::string bytes = read_file(path);
    return read_png(as_bytes(bytes), path.string(), options);
  }
  return read_impl(path.string(), file_format, nullptr, options);
}

std::pair<int, int> read_image_size(const std::filesystem::path& path) {
  const ImageFormat file_format = image_format_for_path(path);
  require_file(path, "image");
  ensure_oiio_threads();
  const std::string name = path.string();
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::create(oiio_format_name(file_format));
  OIIO::ImageSpec spec;
  if (!in || !in->open(name, spec))
    throw InputError(name, "cannot read image: " + take_error(in.get()));
  if (spec.width <= 0 || spec.height <= 0)
    throw InputError(name, format("the image has size {}x{}", spec.width, spec.height));
  return {spec.width, spec.height};
}

Image read_image_from_memory(std::span<const uint8_t> bytes, const std::string& name_for_messages,
                             const ReadOptions& options) {
  if (bytes.empty()) throw InputError(name_for_messages, "image data is empty");
  std::optional<ImageFormat> file_format = format_from_signature(bytes);
  if (!file_format)
    throw InputError(name_for_messages,
                     "image data is not PNG, JPEG, EXR or HDR (unrecognized signature)");
  if (*file_format == ImageFormat::Png) return read_png(bytes, name_for_messages, options);
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  return read_impl(name_for_messages, *file_format, &reader, options);
}

void write_image(const std::filesystem::path& path, const Image& image,
                 const WriteOptions& options) {
  const std::string name = path.string();
  const ImageFormat file_format = image_format_for_path(path);
  if (image.empty())
    throw InputError(name,
                     format("cannot write an empty image ({}x{})", image.width(), image.height()));
  NR_CHECK_MSG(options.png_bits == 8 || options.png_bits == 16, "png_bits must be 8 or 16, got {}",
               options.png_bits);
  NR_CHECK_MSG(options.jpeg_quality >= 1 && options.jpeg_quality <= 100,
               "jpeg_quality must be in [1, 100], got {}", options.jpeg_quality);
  ensure_oiio_threads();
  EncodedImage encoded = encode(image, file_format, options);
  if (encoded.n_nonfinite > 0) {
    // The renderer guards against NaN upstream; one reaching a file is worth a warning.
    static Counter& mapped = counter("image.nonfinite_values_mapped");
    mapped.add(encoded.n_nonfinite);
    log_warn("{}: {} NaN/Inf values written as {}", name, encoded.n_nonfinite,
             file_format == ImageFormat::Hdr ? "0 (NaN, -Inf) or 1e38 (+Inf)"
                                             : "0 (NaN, -Inf) or 1 (+Inf)");
  }

  // Write under a temporary name with the same extension; rename when complete.
  AtomicFile file(path);
  {
    std::unique_ptr<OIIO::ImageOutput> out =
        OIIO::ImageOutput::create(oiio_format_name(file_format));
    if (!out)
      throw InputError(name, str_cat("no OpenImageIO writer for ", to_string(file_format), ": ",
                                     take_error<OIIO::ImageOutput>(nullptr)));
    if (!out->open(file.temp_path().string(), encoded.spec))
      throw InputError(name, "cannot write image: " + take_error(out.get()));
    if (!out->write_image(encoded.type, encoded.data.data()))
      throw InputError(name, "cannot write image: " + take_error(out.get()));
    if (!out->close()) throw InputError(name, "cannot write image: " + take_error(out.get()));
  }
  file.commit();
}

}  // namespace nrlab
