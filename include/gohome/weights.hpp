#pragma once
// safetensors reading and writing. Format: u64 little-endian header length, JSON header
// {name: {dtype, shape, data_offsets}, "__metadata__": {...}}, then raw little-endian data.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "gohome/config.hpp"

namespace gohome {

struct Tensor {
  std::vector<int64_t> shape;
  std::vector<float> data;  // row-major
  int64_t numel() const;
};

struct TensorSpec {
  std::string name;
  std::vector<int64_t> shape;
};

// Every tensor the network of `cfg` needs, with its shape (docs/architecture.md, "Weight names").
std::vector<TensorSpec> expected_tensors(const ModelConfig& cfg);
// Throws WeightsError naming the first tensor of `tensors` that is missing, unexpected or
// misshaped against expected_tensors(cfg), or whose data size differs from its shape.
void check_tensors(const ModelConfig& cfg, const std::map<std::string, Tensor>& tensors);

class WeightsFile {
 public:
  // Throws WeightsError: unreadable, truncated, bad header, wrong format_version, missing or
  // unknown config key, dtype other than F32, a tensor missing, unexpected, or misshaped
  // (the message names the tensor, the expected and the found shape).
  static WeightsFile load(const std::string& path);
  // The same checks on a file's bytes already in memory; `name` goes into the messages.
  static WeightsFile parse(const std::vector<char>& bytes, const std::string& name);
  // Writes any tensor set (no check against cfg, so tests can write bad files); data in name
  // order, contiguous, offsets ascending. WeightsError if a tensor's data and shape disagree.
  static void save(const std::string& path, const ModelConfig& cfg,
                   const std::map<std::string, Tensor>& tensors);
  // The same content without a file (tests, benchmarks); check_tensors() applies.
  static WeightsFile from_tensors(const ModelConfig& cfg, std::map<std::string, Tensor> tensors);

  const ModelConfig& config() const { return config_; }
  const std::map<std::string, Tensor>& tensors() const { return tensors_; }
  const Tensor& at(const std::string& name) const;  // throws WeightsError if absent

 private:
  ModelConfig config_;
  std::map<std::string, Tensor> tensors_;
};

}  // namespace gohome
