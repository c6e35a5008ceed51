// Image sizes read from the first bytes of an encoded image (PNG, JPEG, BMP; TGA by extension),
// shared by texture files and textures embedded in model files. Private to sim.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <utility>

namespace siftservo::sim {

/// Width and height the header of an encoded image declares; nullopt when not recognised.
/// `extension` (lower case, with the dot) names formats without a magic number (".tga").
[[nodiscard]] std::optional<std::pair<long long, long long>> image_header_size(const unsigned char* data, std::size_t size,
                                                                               const std::string& extension);

/// Empty when w x h is within kMaxTextureSide and kMaxTexturePixels, else "image of W x H px is over ...".
[[nodiscard]] std::string texture_size_problem(long long w, long long h);

}  // namespace siftservo::sim
