// URDF text (episode.robot.urdf): robot::parse_urdf, the code path of load_urdf after its file
// checks (the nesting depth scan, urdfdom's parser, the serial-chain and joint checks).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "siftservo/robot/model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    (void)siftservo::robot::parse_urdf(xml, "input.urdf");
  } catch (const siftservo::robot::RobotError& e) {
    siftservo::fuzz::report(e);
  }
  return 0;
}
