// libFuzzer harness: the weights file reader (safetensors header, JSON, tensor table, model
// config), then a Model built from what it accepts. Refusals must be WeightsError or ConfigError;
// anything else escaping is a finding.
#include <cstdint>
#include <vector>

#include "gohome/errors.hpp"
#include "gohome/model.hpp"
#include "gohome/weights.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<char> bytes(reinterpret_cast<const char*>(data), reinterpret_cast<const char*>(data) + size);
  try {
    const gohome::WeightsFile file = gohome::WeightsFile::parse(bytes, "fuzz input");
    gohome::Model model(file);
    (void)model;
  } catch (const gohome::WeightsError&) {
  } catch (const gohome::ConfigError&) {
  }
  return 0;
}
