#include "gohome/weights.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "gohome/errors.hpp"

namespace gohome {

namespace {

using json = nlohmann::json;

static_assert(sizeof(float) == 4, "safetensors F32 needs 4-byte floats");

bool host_is_little_endian() {
  const uint16_t one = 1;
  uint8_t first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

std::string shape_str(const std::vector<int64_t>& s) {
  std::string out = "[";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + "]";
}

int64_t numel_of(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

void add(std::vector<TensorSpec>& v, const std::string& name, std::vector<int64_t> shape) {
  v.push_back({name, std::move(shape)});
}
void add_linear(std::vector<TensorSpec>& v, const std::string& p, int64_t out, int64_t in) {
  add(v, p + ".weight", {out, in});
  add(v, p + ".bias", {out});
}
void add_gru(std::vector<TensorSpec>& v, const std::string& p, int64_t c, int64_t in) {
  add(v, p + ".weight_ih", {3 * c, in});
  add(v, p + ".weight_hh", {3 * c, c});
  add(v, p + ".bias_ih", {3 * c});
  add(v, p + ".bias_hh", {3 * c});
}
void add_encoder(std::vector<TensorSpec>& v, const std::string& p, int64_t in, int64_t c) {
  add(v, p + ".conv.weight", {c, in, 3});
  add(v, p + ".conv.bias", {c});
  add_gru(v, p + ".ugru.bwd", c, c);
  add_gru(v, p + ".ugru.fwd", c, 2 * c);
}
void add_graph(std::vector<TensorSpec>& v, const std::string& p, int64_t c) {
  for (int i = 0; i < 4; ++i) {
    const std::string q = p + "." + std::to_string(i);
    add_linear(v, q + ".self", c, c);
    for (const char* r : kRelationNames) add(v, q + "." + r + ".weight", {c, c});
    add(v, q + ".norm.weight", {c});
    add(v, q + ".norm.bias", {c});
  }
}
void add_attention(std::vector<TensorSpec>& v, const std::string& p, int64_t c) {
  for (const char* l : {"q", "k", "v", "out"}) add_linear(v, p + "." + l, c, c);
  add(v, p + ".norm.weight", {c});
  add(v, p + ".norm.bias", {c});
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw WeightsError("weights file '" + path + "': " + what);
}

std::vector<int64_t> read_int_array(const json& j, const std::string& path,
                                    const std::string& tensor, const char* field) {
  if (!j.is_array())
    fail(path, "tensor '" + tensor + "': '" + field + "' is not an array");
  std::vector<int64_t> out;
  for (const auto& e : j) {
    if (!e.is_number_integer() || e.get<int64_t>() < 0)
      fail(path, "tensor '" + tensor + "': '" + field + "' holds " + e.dump() +
                     ", expected non-negative integers");
    out.push_back(e.get<int64_t>());
  }
  return out;
}

}  // namespace

int64_t Tensor::numel() const { return numel_of(shape); }

std::vector<TensorSpec> expected_tensors(const ModelConfig& cfg) {
  const int64_t c = cfg.channels, rc = cfg.raster_channels;
  std::vector<TensorSpec> v;
  add_encoder(v, "lane_enc", kLanePointDim, c);
  if (cfg.lane_frame == "lane") {  // where the lane lies (its target-frame points), joined with its encoding
    add_linear(v, "lane_pose.0", c, int64_t(cfg.lane_points) * kLanePointDim);
    add_linear(v, "lane_pose.1", c, c);
    add_linear(v, "lane_join", c, 2 * c);
  }
  add_encoder(v, "traj_enc", kAgentStepDim, c);
  add_graph(v, "graph1", c);
  add_attention(v, "l2a", c);
  add_attention(v, "a2a", c);
  add_linear(v, "ego2lanes", c, 2 * c);
  add_graph(v, "graph2", c);
  add_linear(v, "lane_score", 1, c);
  add_linear(v, "raster_long", int64_t(cfg.raster_rows()) * rc, c);
  add_linear(v, "raster_lat", int64_t(cfg.raster_cols()) * rc, c);
  add_linear(v, "image_proj", rc, rc + 1);
  add_linear(v, "cell_hidden", cfg.cell_hidden, 2 * rc + kCellGeomDim);
  add_linear(v, "cell_out", 1, cfg.cell_hidden);
  add_linear(v, "traj_mlp.0", cfg.mlp_hidden, int64_t(kTargetStepDim) * cfg.hist_steps + 2);
  add_linear(v, "traj_mlp.1", cfg.mlp_hidden, cfg.mlp_hidden);
  add_linear(v, "traj_mlp.2", 2 * int64_t(cfg.future_steps), cfg.mlp_hidden);
  return v;
}

void check_tensors(const ModelConfig& cfg, const std::map<std::string, Tensor>& tensors) {
  std::set<std::string> expected;
  for (const TensorSpec& spec : expected_tensors(cfg)) {
    expected.insert(spec.name);
    auto it = tensors.find(spec.name);
    if (it == tensors.end())
      throw WeightsError("weights: tensor '" + spec.name + "' is missing (expected shape " +
                         shape_str(spec.shape) + ")");
    if (it->second.shape != spec.shape)
      throw WeightsError("weights: tensor '" + spec.name + "' has shape " +
                         shape_str(it->second.shape) + ", expected " + shape_str(spec.shape));
    if (static_cast<int64_t>(it->second.data.size()) != it->second.numel())
      throw WeightsError("weights: tensor '" + spec.name + "' holds " +
                         std::to_string(it->second.data.size()) + " values, its shape " +
                         shape_str(spec.shape) + " needs " + std::to_string(it->second.numel()));
  }
  for (const auto& [name, t] : tensors)
    if (!expected.count(name))
      throw WeightsError("weights: unexpected tensor '" + name + "' (shape " + shape_str(t.shape) +
                         "), not part of the network of this config");
}

WeightsFile WeightsFile::load(const std::string& path) {
  if (!host_is_little_endian()) fail(path, "this reader needs a little-endian host");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) fail(path, "cannot open for reading");
  const std::streamoff size = in.tellg();
  if (size < 0) fail(path, "cannot read the file size");
  std::vector<char> bytes(static_cast<size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(bytes.data(), size)) fail(path, "read error");
  return parse(bytes, path);
}

namespace {

// The JSON header of a safetensors file; header_len is its length in bytes.
json read_header(const std::vector<char>& bytes, const std::string& path, uint64_t& header_len) {
  const uint64_t file_size = bytes.size();
  if (file_size < 8) fail(path, "truncated: " + std::to_string(file_size) + " bytes, no header length");
  std::memcpy(&header_len, bytes.data(), 8);
  if (header_len > file_size - 8)
    fail(path, "truncated: header length " + std::to_string(header_len) + " beyond the file (" +
                   std::to_string(file_size) + " bytes)");
  json header;
  try {
    header = json::parse(bytes.begin() + 8, bytes.begin() + 8 + static_cast<std::ptrdiff_t>(header_len));
  } catch (const json::exception& e) {
    fail(path, std::string("header is not valid JSON: ") + e.what());
  }
  if (!header.is_object()) fail(path, "header is not a JSON object");
  return header;
}

// The metadata: format version, then the model config.
ModelConfig read_config(const json& header, const std::string& path) {
  auto meta = header.find("__metadata__");
  if (meta == header.end() || !meta->is_object()) fail(path, "no '__metadata__' in the header");
  auto version = meta->find("format_version");
  const std::string want_version = std::to_string(kFormatVersion);
  if (version == meta->end()) fail(path, "'__metadata__' has no 'format_version'");
  if (!version->is_string() || version->get<std::string>() != want_version)
    fail(path, "format_version is " + version->dump() + ", this build reads \"" + want_version + "\"");
  auto config_text = meta->find("gohome_config");
  if (config_text == meta->end()) fail(path, "'__metadata__' has no 'gohome_config'");
  if (!config_text->is_string())
    fail(path, "'gohome_config' must be a string holding JSON (safetensors metadata is strings)");
  try {
    return ModelConfig::from_json(config_text->get<std::string>());
  } catch (const std::exception& e) {
    fail(path, std::string("gohome_config: ") + e.what());
  }
}

// One tensor's header entry and its data; data is the file's data section.
Tensor read_tensor(const std::string& name, const json& e, const char* data, uint64_t data_size,
                   const std::string& path) {
  if (!e.is_object()) fail(path, "tensor '" + name + "': entry is not an object");
  auto dtype = e.find("dtype");
  if (dtype == e.end() || !dtype->is_string())
    fail(path, "tensor '" + name + "': no dtype");
  if (dtype->get<std::string>() != "F32")
    fail(path, "tensor '" + name + "': dtype " + dtype->get<std::string>() + ", expected F32");
  if (!e.contains("shape")) fail(path, "tensor '" + name + "': no shape");
  if (!e.contains("data_offsets")) fail(path, "tensor '" + name + "': no data_offsets");
  Tensor t;
  t.shape = read_int_array(e["shape"], path, name, "shape");
  const std::vector<int64_t> offsets = read_int_array(e["data_offsets"], path, name, "data_offsets");
  if (offsets.size() != 2 || offsets[0] > offsets[1])
    fail(path, "tensor '" + name + "': data_offsets " + shape_str(offsets) +
                   " is not [begin, end] with begin <= end");
  // The shape's size, bounded by the file before anything multiplies or allocates it.
  uint64_t values = 1;
  const bool empty = std::find(t.shape.begin(), t.shape.end(), 0) != t.shape.end();
  for (int64_t d : t.shape) {
    if (empty) break;
    if (values > data_size / sizeof(float) / static_cast<uint64_t>(d))
      fail(path, "tensor '" + name + "': shape " + shape_str(t.shape) + " holds more values than the " +
                     std::to_string(data_size) + " data bytes of the file");
    values *= static_cast<uint64_t>(d);
  }
  const uint64_t begin = static_cast<uint64_t>(offsets[0]), end = static_cast<uint64_t>(offsets[1]);
  if (end > data_size)
    fail(path, "truncated: tensor '" + name + "' data_offsets " + shape_str(offsets) +
                   " beyond the " + std::to_string(data_size) + " data bytes");
  const uint64_t need = static_cast<uint64_t>(t.numel()) * sizeof(float);
  if (end - begin != need)
    fail(path, "tensor '" + name + "': data_offsets " + shape_str(offsets) + " span " +
                   std::to_string(end - begin) + " bytes, shape " + shape_str(t.shape) +
                   " needs " + std::to_string(need));
  t.data.resize(static_cast<size_t>(t.numel()));
  if (need) std::memcpy(t.data.data(), data + begin, need);
  return t;
}

}  // namespace

WeightsFile WeightsFile::parse(const std::vector<char>& bytes, const std::string& path) {
  if (!host_is_little_endian()) fail(path, "this reader needs a little-endian host");
  uint64_t header_len = 0;
  const json header = read_header(bytes, path, header_len);
  WeightsFile out;
  out.config_ = read_config(header, path);
  const uint64_t data_start = 8 + header_len, data_size = bytes.size() - data_start;
  for (auto it = header.begin(); it != header.end(); ++it)
    if (it.key() != "__metadata__")
      out.tensors_.emplace(it.key(), read_tensor(it.key(), it.value(), bytes.data() + data_start, data_size, path));
  try {
    check_tensors(out.config_, out.tensors_);
  } catch (const WeightsError& e) {
    std::string msg = e.what();
    if (msg.rfind("weights: ", 0) == 0) msg.erase(0, 9);
    fail(path, msg);
  }
  return out;
}

void WeightsFile::save(const std::string& path, const ModelConfig& cfg,
                       const std::map<std::string, Tensor>& tensors) {
  if (!host_is_little_endian()) fail(path, "this writer needs a little-endian host");
  json header = json::object();
  header["__metadata__"] = {{"format_version", std::to_string(kFormatVersion)},
                            {"gohome_config", cfg.to_json()}};
  uint64_t offset = 0;
  for (const auto& [name, t] : tensors) {
    if (name == "__metadata__") fail(path, "'__metadata__' is not a tensor name");
    if (static_cast<int64_t>(t.data.size()) != t.numel())
      fail(path, "tensor '" + name + "' holds " + std::to_string(t.data.size()) +
                     " values, its shape " + shape_str(t.shape) + " needs " +
                     std::to_string(t.numel()));
    const uint64_t bytes = t.data.size() * sizeof(float);
    header[name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');  // data 8-byte aligned, as safetensors writes it
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) fail(path, "cannot open for writing");
  const uint64_t len = text.size();
  char len_bytes[8];
  std::memcpy(len_bytes, &len, 8);
  out.write(len_bytes, 8);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  for (const auto& [name, t] : tensors)
    out.write(reinterpret_cast<const char*>(t.data.data()),
              static_cast<std::streamsize>(t.data.size() * sizeof(float)));
  out.close();
  if (!out) fail(path, "write error");
}

WeightsFile WeightsFile::from_tensors(const ModelConfig& cfg,
                                      std::map<std::string, Tensor> tensors) {
  check_tensors(cfg, tensors);
  WeightsFile w;
  w.config_ = cfg;
  w.tensors_ = std::move(tensors);
  return w;
}

const Tensor& WeightsFile::at(const std::string& name) const {
  auto it = tensors_.find(name);
  if (it == tensors_.end()) throw WeightsError("weights: tensor '" + name + "' is absent");
  return it->second;
}

}  // namespace gohome
