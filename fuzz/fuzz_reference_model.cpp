// Reference model files (docs/reference-model-format.md): ReferenceModel::load on a scratch file.
#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"
#include "siftservo/servo/reference_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = siftservo::fuzz::write_scratch("input.model", data, size);
  try {
    (void)siftservo::servo::ReferenceModel::load(path);
  } catch (const siftservo::servo::ModelFileError& e) {
    siftservo::fuzz::report(e);
  }
  return 0;
}
