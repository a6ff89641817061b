// Writes a model file with random weights and the default ModelConfig. For the demo and tests
// until trained weights are bundled: predictions from it are plausible in shape only.
//   gohome_random_weights OUT.safetensors [SEED]
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "gohome/errors.hpp"
#include "gohome/model.hpp"
#include "gohome/weights.hpp"

#include "cli.hpp"

namespace {
void usage(FILE* to) {
  std::fprintf(to,
               "gohome_random_weights OUT.safetensors [SEED]: writes a model file with random weights\n"
               "(default ModelConfig, seed default 0). For the demo and tests only: its predictions\n"
               "are plausible in shape, not a trained model.\n");
}
}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    usage(stdout);
    return 0;
  }
  if (argc < 2 || argc > 3 || argv[1][0] == '-') {
    if (argc >= 2 && argv[1][0] == '-')
      std::fprintf(stderr, "gohome_random_weights: unknown option %s (OUT may not start with '-')\n", argv[1]);
    usage(stderr);
    return 2;
  }
  const std::string out = argv[1];
  unsigned seed = 0;
  if (argc == 3) {
    long long v = 0;
    if (!gohome::cli::parse_integer(argv[2], v) || v < 0 || v > 0xffffffffLL) {
      std::fprintf(stderr, "gohome_random_weights: SEED must be an integer in [0, 4294967295], got '%s'\n",
                   argv[2]);
      return 2;
    }
    seed = static_cast<unsigned>(v);
  }
  try {
    const gohome::ModelConfig cfg;  // defaults: the values used when creating a model
    const auto tensors = gohome::Model::random_tensors(cfg, seed);
    gohome::WeightsFile::save(out, cfg, tensors);
    std::printf("wrote %s: RANDOM weights (seed %u, %zu tensors), not a trained model\n",
                out.c_str(), seed, tensors.size());
  } catch (const gohome::Error& e) {
    std::fprintf(stderr, "gohome_random_weights: %s\n", e.what());
    return 1;
  }
  return 0;
}
