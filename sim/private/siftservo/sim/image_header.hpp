// Image sizes read from the header of an encoded image (PNG, JPEG, BMP, TIFF, PBM/PGM/PPM; TGA
// by extension),
// and the guarded decode of untrusted image bytes, shared by texture files and textures embedded
// in model files. Private to sim.
#pragma once

#include <cstddef>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>

#include "siftservo/sim/types.hpp"

namespace siftservo::sim {

/// Width and height the header of an encoded image declares; nullopt when not recognised (no
/// PNG IHDR, no JPEG frame header, no TIFF ImageWidth and ImageLength in the first directory, no
/// PBM/PGM/PPM width and height, a TGA header of an unknown type or depth, ...).
/// `extension` (lower case, with the dot) names formats without a magic number (".tga").
[[nodiscard]] std::optional<std::pair<long long, long long>> image_header_size(const unsigned char* data,
                                                                               std::size_t size,
                                                                               const std::string& extension);

/// Empty when w x h is within kMaxTextureSide and kMaxTexturePixels, else "image of W x H px is over ...".
[[nodiscard]] std::string texture_size_problem(long long w, long long h);

/// An image over the texture limits: the message is the problem alone (no file name).
class TextureLimitError : public SimError {
 public:
  using SimError::SimError;
};

/// Decoded 8-bit BGR, or empty with the reason.
struct DecodedImage {
  cv::Mat image;
  std::string problem;
};

/// Decodes untrusted image bytes: the format from the signature (PNG, JPEG, BMP) or, for TGA,
/// from `extension`; the header's size checked (throws TextureLimitError over the limits) before
/// the decoder of that format, and of that format only, sees the bytes.
[[nodiscard]] DecodedImage decode_image(const unsigned char* data, std::size_t size, const std::string& extension);

/// An image file through decode_image (throws TextureLimitError for a file over
/// kMaxTextureFileBytes too); a missing file is a problem, not an error.
[[nodiscard]] DecodedImage read_image_file(const std::filesystem::path& path);

/// The first bytes of `data`, quoted, with what is not printable ASCII as \xNN ("\"ply\\nfor\"").
[[nodiscard]] std::string quoted_start(const unsigned char* data, std::size_t size, std::size_t count = 12);

}  // namespace siftservo::sim
