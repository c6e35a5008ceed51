// Poses files of `teach --image --views DIR --poses FILE`: demo::read_view_poses on a scratch
// file whose views name images in the scratch folder (one 32 x 24 grey image, view.png, exists).
// Refusals are cli::UsageError.
#include <cstddef>
#include <cstdint>
#include <opencv2/imgcodecs.hpp>

#include "fuzz_common.hpp"
#include "siftservo/cli/cli.hpp"
#include "siftservo/demo/camera_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool image =
      cv::imwrite((siftservo::fuzz::scratch_dir() / "view.png").string(), cv::Mat(24, 32, CV_8UC1, cv::Scalar(128)));
  if (!image) std::abort();
  const auto path = siftservo::fuzz::write_scratch("poses.txt", data, size);
  try {
    const auto views =
        siftservo::demo::read_view_poses(siftservo::fuzz::scratch_dir().string(), path.string(), cv::Size(32, 24));
    if (views.empty() || views.size() > 256) std::abort();  // the reader's own promise
  } catch (const siftservo::cli::UsageError& e) {
    siftservo::fuzz::report(e);
  }
  return 0;
}
