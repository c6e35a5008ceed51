// Scenario YAML: parse_scenario, the code path of load_scenario (which reads the file and parses
// its text). Relative paths in the input resolve against the scratch folder.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "fuzz_model_cache.hpp"
#include "siftservo/demo/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)siftservo::demo::parse_scenario(text, siftservo::fuzz::scratch_dir() / "scenario.yaml",
                                          &siftservo::fuzz::model_cache());
  } catch (const siftservo::demo::ScenarioError& e) {
    siftservo::fuzz::report(e);
  } catch (const siftservo::sim::SimError& e) {
    siftservo::fuzz::report(e);
  }
  return 0;
}
