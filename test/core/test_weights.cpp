// safetensors reader and writer: round trip, layout, and every documented error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "gohome/errors.hpp"
#include "gohome/weights.hpp"

using namespace gohome;
using json = nlohmann::json;

namespace {

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "gohome_weights_" + name + ".safetensors";
}

ModelConfig small_config() {
  ModelConfig cfg;
  cfg.channels = 16;
  cfg.num_heads = 4;
  cfg.max_lanes = 32;
  cfg.max_agents = 8;
  cfg.mlp_hidden = 24;
  return cfg;
}

// Filled here from the expected shapes; values unique per tensor so mix-ups show.
std::map<std::string, Tensor> filled_tensors(const ModelConfig& cfg) {
  std::map<std::string, Tensor> out;
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-1, 1);
  for (const TensorSpec& s : expected_tensors(cfg)) {
    Tensor t;
    t.shape = s.shape;
    int64_t n = 1;
    for (int64_t d : s.shape) n *= d;
    t.data.resize(n);
    for (float& v : t.data) v = u(rng);
    out[s.name] = t;
  }
  return out;
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
void write_all(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), bytes.size());
}

struct Parsed {
  json header;
  std::string data;
};
Parsed parse_file(const std::string& bytes) {
  uint64_t len;
  std::memcpy(&len, bytes.data(), 8);
  return {json::parse(bytes.substr(8, len)), bytes.substr(8 + len)};
}
std::string assemble(const json& header, const std::string& data) {
  std::string h = header.dump();
  uint64_t len = h.size();
  std::string out(8, '\0');
  std::memcpy(&out[0], &len, 8);
  return out + h + data;
}

// Loads `path` and returns the WeightsError message (fails the test if nothing is thrown).
std::string load_error(const std::string& path) {
  try {
    WeightsFile::load(path);
  } catch (const WeightsError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a WeightsError: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "load succeeded";
  return "";
}

#define EXPECT_CONTAINS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "message: " << (text)

}  // namespace

TEST(Weights, ExpectedTensorsFollowTheSpecList) {
  ModelConfig cfg;  // C 64, h 40, w 8, Rc 8, Th 10, T 30
  // Written from docs/architecture.md "Weight names".
  std::map<std::string, std::vector<int64_t>> spec;
  for (std::string enc : {"lane_enc", "traj_enc"}) {
    const int64_t in = enc == "lane_enc" ? 5 : 6;
    spec[enc + ".conv.weight"] = {64, in, 3};
    spec[enc + ".conv.bias"] = {64};
    for (std::string dir : {"bwd", "fwd"}) {
      spec[enc + ".ugru." + dir + ".weight_ih"] = {192, dir == "bwd" ? 64 : 128};
      spec[enc + ".ugru." + dir + ".weight_hh"] = {192, 64};
      spec[enc + ".ugru." + dir + ".bias_ih"] = {192};
      spec[enc + ".ugru." + dir + ".bias_hh"] = {192};
    }
  }
  for (std::string g : {"graph1", "graph2"})
    for (int i = 0; i < 4; ++i) {
      std::string p = g + "." + std::to_string(i) + ".";
      spec[p + "self.weight"] = {64, 64};
      spec[p + "self.bias"] = {64};
      for (std::string r : {"pred", "succ", "left", "right"}) spec[p + r + ".weight"] = {64, 64};
      spec[p + "norm.weight"] = {64};
      spec[p + "norm.bias"] = {64};
    }
  for (std::string a : {"l2a", "a2a"}) {
    for (std::string l : {"q", "k", "v", "out"}) {
      spec[a + "." + l + ".weight"] = {64, 64};
      spec[a + "." + l + ".bias"] = {64};
    }
    spec[a + ".norm.weight"] = {64};
    spec[a + ".norm.bias"] = {64};
  }
  auto lin = [&](const std::string& n, int64_t o, int64_t i) {
    spec[n + ".weight"] = {o, i};
    spec[n + ".bias"] = {o};
  };
  lin("ego2lanes", 64, 128);
  lin("lane_score", 1, 64);
  lin("raster_long", 40 * 8, 64);
  lin("raster_lat", 8 * 8, 64);
  lin("image_proj", 8, 9);
  lin("cell_hidden", 16, 22);
  lin("cell_out", 1, 16);
  lin("traj_mlp.0", 64, 32);
  lin("traj_mlp.1", 64, 64);
  lin("traj_mlp.2", 60, 64);

  auto got = expected_tensors(cfg);
  std::set<std::string> names;
  for (const auto& s : got) {
    EXPECT_TRUE(names.insert(s.name).second) << "duplicate " << s.name;
    ASSERT_TRUE(spec.count(s.name)) << "not in the spec: " << s.name;
    EXPECT_EQ(s.shape, spec[s.name]) << s.name;
  }
  EXPECT_EQ(got.size(), spec.size());
}

TEST(Weights, RoundTripAndLayout) {
  const ModelConfig cfg = small_config();
  const auto tensors = filled_tensors(cfg);
  const std::string path = temp_path("roundtrip");
  WeightsFile::save(path, cfg, tensors);

  WeightsFile w = WeightsFile::load(path);
  EXPECT_EQ(w.config().to_json(), cfg.to_json());
  EXPECT_EQ(w.config().channels, 16);
  ASSERT_EQ(w.tensors().size(), tensors.size());
  for (const auto& [name, t] : tensors) {
    const Tensor& r = w.at(name);
    EXPECT_EQ(r.shape, t.shape) << name;
    ASSERT_EQ(r.data.size(), t.data.size()) << name;
    EXPECT_EQ(std::memcmp(r.data.data(), t.data.data(), t.data.size() * 4), 0) << name;
  }
  EXPECT_THROW(w.at("nope"), WeightsError);

  // Layout: header padded to 8 bytes, offsets contiguous from 0 and ascending, covering the data.
  const std::string bytes = read_all(path);
  uint64_t len;
  std::memcpy(&len, bytes.data(), 8);
  EXPECT_EQ(len % 8, 0u);
  Parsed p = parse_file(bytes);
  EXPECT_EQ(p.header["__metadata__"]["format_version"], "1");
  EXPECT_TRUE(p.header["__metadata__"]["gohome_config"].is_string());
  std::vector<std::pair<uint64_t, uint64_t>> spans;
  for (auto it = p.header.begin(); it != p.header.end(); ++it) {
    if (it.key() == "__metadata__") continue;
    EXPECT_EQ(it.value()["dtype"], "F32");
    spans.push_back({it.value()["data_offsets"][0], it.value()["data_offsets"][1]});
  }
  std::sort(spans.begin(), spans.end());
  uint64_t at = 0;
  for (auto [b, e] : spans) {
    EXPECT_EQ(b, at);
    at = e;
  }
  EXPECT_EQ(at, p.data.size());
  std::remove(path.c_str());
}

TEST(Weights, FromTensorsChecksLikeLoad) {
  const ModelConfig cfg = small_config();
  auto tensors = filled_tensors(cfg);
  EXPECT_NO_THROW(WeightsFile::from_tensors(cfg, tensors));
  tensors.erase("a2a.k.bias");
  EXPECT_THROW(WeightsFile::from_tensors(cfg, tensors), WeightsError);
}

TEST(Weights, UnreadableFile) {
  EXPECT_CONTAINS(load_error("/nonexistent/dir/x.safetensors"), "cannot open");
}

TEST(Weights, TruncatedFiles) {
  const ModelConfig cfg = small_config();
  const std::string path = temp_path("trunc");
  WeightsFile::save(path, cfg, filled_tensors(cfg));
  const std::string bytes = read_all(path);
  uint64_t len;
  std::memcpy(&len, bytes.data(), 8);

  write_all(path, bytes.substr(0, 5));  // not even a header length
  EXPECT_CONTAINS(load_error(path), "truncated");
  write_all(path, bytes.substr(0, 8 + len / 2));  // header cut
  EXPECT_CONTAINS(load_error(path), "header length");
  write_all(path, bytes.substr(0, bytes.size() - 4));  // last tensor's data cut
  std::string msg = load_error(path);
  EXPECT_CONTAINS(msg, "truncated");
  // The tensor with the last offsets is named.
  Parsed p = parse_file(bytes);
  std::string last;
  uint64_t last_end = 0;
  for (auto it = p.header.begin(); it != p.header.end(); ++it)
    if (it.key() != "__metadata__" && it.value()["data_offsets"][1].get<uint64_t>() > last_end) {
      last_end = it.value()["data_offsets"][1];
      last = it.key();
    }
  EXPECT_CONTAINS(msg, "'" + last + "'");
  std::remove(path.c_str());
}

TEST(Weights, BadJsonHeader) {
  const std::string path = temp_path("badjson");
  std::string h = "{\"a\": [1, 2";
  uint64_t len = h.size();
  std::string bytes(8, '\0');
  std::memcpy(&bytes[0], &len, 8);
  write_all(path, bytes + h);
  EXPECT_CONTAINS(load_error(path), "not valid JSON");
  std::remove(path.c_str());
}

TEST(Weights, MisshapedTensorNamesExpectedAndFound) {
  const ModelConfig cfg = small_config();
  auto tensors = filled_tensors(cfg);
  tensors["graph2.1.left.weight"] = Tensor{{16, 8}, std::vector<float>(128, 0.5f)};
  const std::string path = temp_path("shape");
  WeightsFile::save(path, cfg, tensors);
  const std::string msg = load_error(path);
  EXPECT_CONTAINS(msg, "graph2.1.left.weight");
  EXPECT_CONTAINS(msg, "[16, 8]");
  EXPECT_CONTAINS(msg, "[16, 16]");
  std::remove(path.c_str());
}

TEST(Weights, MissingAndUnexpectedTensors) {
  const ModelConfig cfg = small_config();
  const std::string path = temp_path("missing");
  auto tensors = filled_tensors(cfg);
  tensors.erase("lane_enc.ugru.fwd.weight_hh");
  WeightsFile::save(path, cfg, tensors);
  std::string msg = load_error(path);
  EXPECT_CONTAINS(msg, "lane_enc.ugru.fwd.weight_hh");
  EXPECT_CONTAINS(msg, "missing");

  tensors = filled_tensors(cfg);
  tensors["decoder.extra.weight"] = Tensor{{2}, {1, 2}};
  WeightsFile::save(path, cfg, tensors);
  msg = load_error(path);
  EXPECT_CONTAINS(msg, "decoder.extra.weight");
  EXPECT_CONTAINS(msg, "unexpected");
  std::remove(path.c_str());
}

TEST(Weights, WrongDtypeAndOffsets) {
  const ModelConfig cfg = small_config();
  const std::string path = temp_path("dtype");
  WeightsFile::save(path, cfg, filled_tensors(cfg));
  const Parsed p = parse_file(read_all(path));

  json h = p.header;
  h["cell_out.weight"]["dtype"] = "F16";
  write_all(path, assemble(h, p.data));
  std::string msg = load_error(path);
  EXPECT_CONTAINS(msg, "cell_out.weight");
  EXPECT_CONTAINS(msg, "F16");

  h = p.header;
  auto& off = h["image_proj.bias"]["data_offsets"];
  off[1] = off[1].get<uint64_t>() - 4;  // one float short of the shape
  write_all(path, assemble(h, p.data));
  msg = load_error(path);
  EXPECT_CONTAINS(msg, "image_proj.bias");
  EXPECT_CONTAINS(msg, "data_offsets");
  std::remove(path.c_str());
}

TEST(Weights, ShapesAreBoundedByTheFileBeforeAnythingIsAllocated) {
  const ModelConfig cfg = small_config();
  const std::string path = temp_path("huge_shape");
  WeightsFile::save(path, cfg, filled_tensors(cfg));
  const Parsed p = parse_file(read_all(path));
  // 2^31 x 2^31 x 4 values: the product overflows int64, and would be 2^64 bytes if it did not.
  for (json shape : {json::array({2147483648LL, 2147483648LL, 4}), json::array({1LL << 40}),
                     json::array({4611686018427387904LL, 4})}) {
    json h = p.header;
    h["cell_out.weight"]["shape"] = shape;
    h["cell_out.weight"]["data_offsets"] = json::array({0, 0});
    write_all(path, assemble(h, p.data));
    const std::string msg = load_error(path);
    EXPECT_CONTAINS(msg, "cell_out.weight");
    EXPECT_CONTAINS(msg, "holds more values than the");
  }
  // A config naming huge buffers is refused by name, before the model is built.
  json h = p.header;
  json c = json::parse(h["__metadata__"]["gohome_config"].get<std::string>());
  c["max_lanes"] = 1000000000;
  h["__metadata__"]["gohome_config"] = c.dump();
  write_all(path, assemble(h, p.data));
  EXPECT_CONTAINS(load_error(path), "'max_lanes' is 1000000000, above the bound");
  std::remove(path.c_str());
}

TEST(Weights, WrongFormatVersionAndBadConfig) {
  const ModelConfig cfg = small_config();
  const std::string path = temp_path("version");
  WeightsFile::save(path, cfg, filled_tensors(cfg));
  const Parsed p = parse_file(read_all(path));

  json h = p.header;
  h["__metadata__"]["format_version"] = "2";
  write_all(path, assemble(h, p.data));
  std::string msg = load_error(path);
  EXPECT_CONTAINS(msg, "format_version");
  EXPECT_CONTAINS(msg, "\"2\"");

  h = p.header;
  h["__metadata__"].erase("format_version");
  write_all(path, assemble(h, p.data));
  EXPECT_CONTAINS(load_error(path), "format_version");

  h = p.header;
  h.erase("__metadata__");
  write_all(path, assemble(h, p.data));
  EXPECT_CONTAINS(load_error(path), "__metadata__");

  // A config lacking a key: no default is taken from code.
  h = p.header;
  json c = json::parse(h["__metadata__"]["gohome_config"].get<std::string>());
  c.erase("top_k");
  h["__metadata__"]["gohome_config"] = c.dump();
  write_all(path, assemble(h, p.data));
  msg = load_error(path);
  EXPECT_CONTAINS(msg, "gohome_config");
  EXPECT_CONTAINS(msg, "top_k");
  std::remove(path.c_str());
}

TEST(Weights, SaveRejectsDataShapeMismatch) {
  std::map<std::string, Tensor> t;
  t["x"] = Tensor{{2, 2}, {1, 2, 3}};
  try {
    WeightsFile::save(temp_path("bad_save"), small_config(), t);
    FAIL();
  } catch (const WeightsError& e) {
    EXPECT_CONTAINS(e.what(), "'x'");
  }
}
