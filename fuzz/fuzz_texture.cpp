// The image header reader, then texture decoding through the checked decoder (decode_image: the
// header's size checked against the limits before the decoder of the format the signature names
// sees the bytes). PNG, JPEG and BMP are told by their signature; everything else is tried as
// TGA, the format without one.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "siftservo/sim/image_header.hpp"
#include "siftservo/sim/mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The header reader alone (TIFF and PBM/PGM/PPM reach no texture decoder but are a user's
  // images, checked by it before OpenCV decodes them): no read past the end, no overflow.
  for (const char* extension : {".tga", ".tif"}) (void)siftservo::sim::image_header_size(data, size, extension);
  try {
    const auto decoded = siftservo::sim::decode_image(data, size, ".tga");
    // Either an 8-bit BGR image or a reason.
    if (decoded.image.empty() == decoded.problem.empty()) std::abort();
    if (!decoded.image.empty() && decoded.image.type() != CV_8UC3) std::abort();
    // Never more than the limits the header check lets through.
    if (decoded.image.cols > siftservo::sim::kMaxTextureSide || decoded.image.rows > siftservo::sim::kMaxTextureSide ||
        static_cast<long long>(decoded.image.cols) * decoded.image.rows > siftservo::sim::kMaxTexturePixels)
      std::abort();
  } catch (const siftservo::sim::TextureLimitError&) {
  }
  return 0;
}
