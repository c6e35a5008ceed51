// Camera files of `teach --image --camera` (YAML; the JSON and XML forms go through the same
// checks and OpenCV's other parsers): demo::read_camera_file on a scratch file, for a 320 x 240
// image. Refusals are cli::UsageError.
#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"
#include "siftservo/cli/cli.hpp"
#include "siftservo/demo/camera_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = siftservo::fuzz::write_scratch("camera.yaml", data, size);
  try {
    const siftservo::servo::Intrinsics K = siftservo::demo::read_camera_file(path.string(), 320, 240);
    K.validate();  // whatever it returns is a camera the servo takes
  } catch (const siftservo::cli::UsageError& e) {
    siftservo::fuzz::report(e);
  }
  return 0;
}
