// Reading and writing images through OpenImageIO. The format follows the file extension
// (case-insensitive): .exr (OpenEXR, linear float or half), .hdr (Radiance RGBE, linear),
// .png and .jpg/.jpeg (8-bit; PNG also 16-bit).
//
// Colour spaces: an Image in memory holds linear values. PNG and JPEG files hold sRGB-encoded
// values, so by default reading decodes them to linear and writing encodes linear values to
// sRGB; LdrEncoding::Raw keeps the stored [0, 1] values instead (normal, roughness and other
// data textures, or images that are already display-encoded such as to_display()'s output).
// Alpha is never sRGB-encoded. EXR and HDR are always linear and ignore the encoding option.
//
// Alpha: values are kept as stored, never (un)premultiplied: PNG alpha is straight
// (unassociated) by the PNG specification, EXR alpha is associated by the EXR convention. An
// image with alpha always has 4 channels in memory (a grey + alpha file is read as RGBA).
//
// Every error is an InputError naming the file (or the name given for an in-memory image).
// Every write is atomic (AtomicFile): no half-written file ever appears under the final name.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "core/image/image.h"

namespace nrlab {

/// The file formats nrlab reads and writes.
enum class ImageFormat { Exr, Hdr, Png, Jpeg };

/// "exr", "hdr", "png" or "jpeg".
std::string_view to_string(ImageFormat format);
/// True for the 8/16-bit sRGB-encoded formats (PNG, JPEG).
bool is_ldr(ImageFormat format);
/// The format implied by the extension of `path` (case-insensitive); InputError naming the file
/// and listing the supported extensions otherwise.
ImageFormat image_format_for_path(const std::filesystem::path& path);

/// How the [0, 1] values of PNG and JPEG files relate to the linear values of an Image.
enum class LdrEncoding {
  Srgb,  ///< the file is sRGB-encoded: decode on read, encode on write (the default)
  Raw,   ///< the file holds the values themselves (data textures, display-encoded images)
};

/// "srgb" or "raw".
std::string_view to_string(LdrEncoding encoding);

/// Options of read_image().
struct ReadOptions {
  /// Interpretation of PNG/JPEG colour channels; ignored for EXR and HDR (always linear).
  LdrEncoding ldr_encoding = LdrEncoding::Srgb;

  std::string to_string() const;
};

/// Options of write_image().
struct WriteOptions {
  /// Encoding of PNG/JPEG colour channels; ignored for EXR and HDR (always linear).
  LdrEncoding ldr_encoding = LdrEncoding::Srgb;
  /// EXR: store 16-bit half floats instead of 32-bit floats (values beyond 65504 become Inf).
  bool exr_half = false;
  /// PNG bit depth: 8 or 16.
  int png_bits = 8;
  /// JPEG quality in [1, 100]; chroma is not subsampled (4:4:4), so colour edges survive.
  int jpeg_quality = 95;

  std::string to_string() const;
};

/// Reads an image file as linear values (see the file comment for LDR encoding and alpha).
/// Channels: 1 (grey), 3 (RGB) or 4 (RGBA) for PNG/JPEG; 3 for HDR; 1 to 4 as stored for EXR
/// (an EXR whose data window differs from its display window is placed into the display window,
/// zero outside the data). InputError naming the file when it is missing, has an unsupported
/// extension, is corrupt or truncated, has zero size or more than 4 channels.
Image read_image(const std::filesystem::path& path, const ReadOptions& options = {});

/// The width and height of an image file from its header, without decoding the pixels (what a
/// dataset check needs). InputError naming the file when it is missing or not a readable image.
std::pair<int, int> read_image_size(const std::filesystem::path& path);

/// Reads an encoded image held in memory (a glTF buffer view, an archive member). The format is
/// recognized from the data's signature (PNG, JPEG, EXR or HDR), not from a name.
/// `name_for_messages` names the data in errors ("scene.gltf: image 3").
Image read_image_from_memory(std::span<const uint8_t> bytes, const std::string& name_for_messages,
                             const ReadOptions& options = {});

/// Writes `image` atomically in the format given by the extension of `path` (its folder is
/// created if needed). Channel handling per format:
///  - EXR: every channel as is (named Y, RG, RGB or RGBA); NaN and Inf are kept.
///  - HDR: RGB only: grey is broadcast, alpha dropped, 2 channels written as (c0, c1, 0).
///    RGBE holds no negative or non-finite values: NaN and negatives become 0, values above
///    1e38 (including +Inf) become 1e38.
///  - PNG: grey, RGB or RGBA (2 channels written as RGB (c0, c1, 0)).
///  - JPEG: grey or RGB; alpha is dropped (2 channels written as RGB (c0, c1, 0)).
/// PNG/JPEG values are clamped to [0, 1] after encoding: NaN and -Inf are written as 0, +Inf as
/// 1 (a NaN must not turn into a bright pixel that hides it, nor abort the write of a preview).
/// Mapping non-finite values (PNG, JPEG, HDR) logs a warning and adds them to the counter
/// "image.nonfinite_values_mapped".
/// InputError naming the file for an unsupported extension, an empty image or a failed write.
void write_image(const std::filesystem::path& path, const Image& image,
                 const WriteOptions& options = {});

}  // namespace nrlab
