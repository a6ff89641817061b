#pragma once
// A small Predictor with random weights for the harnesses: fast enough for thousands of
// predictions a minute, and the same code path as a trained model. The Predictor reads weights
// from a file only, so they go through a temporary one.
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "gohome/model.hpp"
#include "gohome/predictor.hpp"
#include "gohome/weights.hpp"

namespace gohome::fuzz {

inline std::unique_ptr<Predictor> random_predictor(unsigned seed) {
  ModelConfig cfg;
  cfg.channels = 16;
  cfg.mlp_hidden = 16;
  cfg.num_heads = 2;
  const std::string path = "/tmp/gohome_fuzz_" + std::to_string(::getpid()) + "_" + std::to_string(seed) +
                           ".safetensors";
  WeightsFile::save(path, cfg, Model::random_tensors(cfg, seed));
  auto predictor = std::make_unique<Predictor>(std::vector<std::string>{path});
  ::unlink(path.c_str());
  return predictor;
}

}  // namespace gohome::fuzz
