// libFuzzer harness: the model config reader (JSON text -> ModelConfig, validated). A config it
// accepts must survive its own round trip unchanged.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "gohome/config.hpp"
#include "gohome/errors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const gohome::ModelConfig cfg = gohome::ModelConfig::from_json(text);
    const std::string again = cfg.to_json();
    if (gohome::ModelConfig::from_json(again).to_json() != again) std::abort();
  } catch (const gohome::ConfigError&) {
  }
  return 0;
}
