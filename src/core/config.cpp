#include "gohome/config.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "gohome/errors.hpp"

namespace gohome {
namespace {

using nlohmann::json;

// The one list of config keys: to_json, from_json and the unknown-key check all walk it.
struct IntField {
  const char* name;
  int ModelConfig::*member;
};
struct RealField {
  const char* name;
  double ModelConfig::*member;
};
constexpr const char* kClassesKey = "classes";
// Added after format 1 files were written: absent means the value those files ran with.
constexpr const char* kLaneFrameKey = "lane_frame";
constexpr const char* kLaneMaxWidthKey = "lane_max_width";
constexpr const char* kLaneFrameAbsent = "target";

const IntField kIntFields[] = {
    {"format_version", &ModelConfig::format_version},
    {"channels", &ModelConfig::channels},
    {"num_heads", &ModelConfig::num_heads},
    {"hist_steps", &ModelConfig::hist_steps},
    {"future_steps", &ModelConfig::future_steps},
    {"max_lanes", &ModelConfig::max_lanes},
    {"max_agents", &ModelConfig::max_agents},
    {"lane_points", &ModelConfig::lane_points},
    {"raster_channels", &ModelConfig::raster_channels},
    {"cell_hidden", &ModelConfig::cell_hidden},
    {"heatmap_rows", &ModelConfig::heatmap_rows},
    {"heatmap_cols", &ModelConfig::heatmap_cols},
    {"top_k", &ModelConfig::top_k},
    {"sampler_mean_shift_steps", &ModelConfig::sampler_mean_shift_steps},
    {"num_modes", &ModelConfig::num_modes},
    {"mlp_hidden", &ModelConfig::mlp_hidden},
};
const RealField kRealFields[] = {
    {"dt", &ModelConfig::dt},
    {"input_range", &ModelConfig::input_range},
    {"lane_split_length", &ModelConfig::lane_split_length},
    {"raster_length", &ModelConfig::raster_length},
    {"raster_width", &ModelConfig::raster_width},
    {"raster_resolution", &ModelConfig::raster_resolution},
    {"heatmap_resolution", &ModelConfig::heatmap_resolution},
    {"heatmap_origin_x", &ModelConfig::heatmap_origin_x},
    {"heatmap_origin_y", &ModelConfig::heatmap_origin_y},
    {"sampler_radius", &ModelConfig::sampler_radius},
    {"feature_scale", &ModelConfig::feature_scale},
};

[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw ConfigError("model config: '" + key + "' " + what);
}

void require_positive(const char* key, int v) {
  if (v <= 0) fail(key, "must be > 0 (got " + std::to_string(v) + ")");
}
void require_positive(const char* key, double v) {
  if (!std::isfinite(v) || v <= 0) fail(key, "must be finite and > 0 (got " + std::to_string(v) + ")");
}
void require_finite(const char* key, double v) {
  if (!std::isfinite(v)) fail(key, "must be finite");
}
// The raster and heatmap sizes are derived by rounding; a length that is not a whole number of
// cells would silently change the covered area.
void require_multiple(const char* key, double length, const char* res_key, double res) {
  const double cells = length / res;
  if (std::abs(cells - std::round(cells)) > 1e-6 || std::round(cells) < 1)
    fail(key, "must be a positive multiple of '" + std::string(res_key) + "'");
}

void require_at_most(const char* key, long long v, long long bound) {
  if (v > bound)
    fail(key, "is " + std::to_string(v) + ", above the bound " + std::to_string(bound) +
                  " (a corrupt file? ConfigLimits in config.hpp)");
}

}  // namespace

void ModelConfig::validate() const {
  if (format_version != kFormatVersion)
    fail("format_version", "is " + std::to_string(format_version) + ", this build reads " +
                               std::to_string(kFormatVersion));
  require_positive("channels", channels);
  require_positive("num_heads", num_heads);
  if (channels % num_heads != 0) fail("num_heads", "must divide 'channels'");
  require_positive("hist_steps", hist_steps);
  require_positive("future_steps", future_steps);
  require_positive("dt", dt);
  require_positive("input_range", input_range);
  require_positive("max_lanes", max_lanes);
  require_positive("max_agents", max_agents);
  if (lane_points < 2) fail("lane_points", "must be >= 2");
  require_positive("lane_split_length", lane_split_length);
  // 0 turns the split off; below 1 m (a typo, a corrupt file) it would cut lanes into slivers.
  if (!std::isfinite(lane_max_width) || (lane_max_width != 0.0 && lane_max_width < 1.0))
    fail(kLaneMaxWidthKey, "must be 0 (off) or >= 1 m (got " + std::to_string(lane_max_width) + ")");
  require_positive("raster_resolution", raster_resolution);
  require_positive("raster_length", raster_length);
  require_positive("raster_width", raster_width);
  require_multiple("raster_length", raster_length, "raster_resolution", raster_resolution);
  require_multiple("raster_width", raster_width, "raster_resolution", raster_resolution);
  require_positive("raster_channels", raster_channels);
  require_positive("cell_hidden", cell_hidden);
  require_positive("heatmap_rows", heatmap_rows);
  require_positive("heatmap_cols", heatmap_cols);
  if (static_cast<long long>(heatmap_rows) * heatmap_cols > ConfigLimits::max_heatmap_pixels)
    fail("heatmap_rows", "times 'heatmap_cols' is above the bound " +
                             std::to_string(ConfigLimits::max_heatmap_pixels) + " pixels (ConfigLimits)");
  require_positive("heatmap_resolution", heatmap_resolution);
  require_finite("heatmap_origin_x", heatmap_origin_x);
  require_finite("heatmap_origin_y", heatmap_origin_y);
  require_positive("top_k", top_k);
  require_positive("sampler_radius", sampler_radius);
  // The steps converge within a few; a large count is a typo that would stall every prediction.
  if (sampler_mean_shift_steps < 0 || sampler_mean_shift_steps > kMaxMeanShiftSteps)
    fail("sampler_mean_shift_steps", "must be in [0, " + std::to_string(kMaxMeanShiftSteps) + "] (got " +
                                         std::to_string(sampler_mean_shift_steps) + ")");
  require_positive("num_modes", num_modes);
  require_positive("mlp_hidden", mlp_hidden);
  require_positive("feature_scale", feature_scale);
  using L = ConfigLimits;
  for (auto [key, v] : {std::pair<const char*, int>{"channels", channels}, {"cell_hidden", cell_hidden},
                        {"mlp_hidden", mlp_hidden}})
    require_at_most(key, v, L::max_width);
  require_at_most("hist_steps", hist_steps, L::max_steps);
  require_at_most("future_steps", future_steps, L::max_steps);
  require_at_most("max_lanes", max_lanes, L::max_lanes);
  require_at_most("top_k", top_k, L::max_lanes);  // above max_lanes it ranks every lane: fine
  require_at_most("max_agents", max_agents, L::max_agents);
  require_at_most("lane_points", lane_points, L::max_lane_points);
  require_at_most("raster_channels", raster_channels, L::max_raster_channels);
  require_at_most("num_modes", num_modes, L::max_modes);
  const double raster_cells_now = std::round(raster_length / raster_resolution) * std::round(raster_width / raster_resolution);
  if (raster_cells_now > L::max_raster_cells)
    fail("raster_length", "times 'raster_width' gives " + std::to_string(static_cast<long long>(raster_cells_now)) +
                              " raster cells, above the bound " + std::to_string(L::max_raster_cells) + " (ConfigLimits)");
  if (lane_frame != "target" && lane_frame != "lane")
    fail(kLaneFrameKey, "must be \"target\" or \"lane\" (got \"" + lane_frame + "\")");
  if (classes.empty()) fail(kClassesKey, "must list at least one agent class");
  for (const auto& c : classes)
    if (c.empty()) fail(kClassesKey, "must not contain an empty name");
}

std::string ModelConfig::to_json() const {
  json j = json::object();
  for (const auto& f : kIntFields) j[f.name] = this->*f.member;
  for (const auto& f : kRealFields) j[f.name] = this->*f.member;
  j[kClassesKey] = classes;
  j[kLaneFrameKey] = lane_frame;
  if (lane_max_width != 0.0) j[kLaneMaxWidthKey] = lane_max_width;
  return j.dump();
}

ModelConfig ModelConfig::from_json(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1E6666
    throw ConfigError(std::string("model config: not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw ConfigError("model config: expected a JSON object");

  ModelConfig cfg;
  size_t known = 0;
  for (const auto& f : kIntFields) {
    auto it = j.find(f.name);
    if (it == j.end()) fail(f.name, "is missing");
    ++known;
    if (!it->is_number_integer()) fail(f.name, "must be an integer, got " + it->dump());
    const bool in_range =
        it->is_number_unsigned()
            ? it->get<unsigned long long>() <= static_cast<unsigned long long>(std::numeric_limits<int>::max())
            : (it->get<long long>() >= std::numeric_limits<int>::min() &&
               it->get<long long>() <= std::numeric_limits<int>::max());
    if (!in_range) fail(f.name, "is out of range: " + it->dump());
    const long long v = it->is_number_unsigned() ? static_cast<long long>(it->get<unsigned long long>())
                                                 : it->get<long long>();
    cfg.*f.member = static_cast<int>(v);
  }
  for (const auto& f : kRealFields) {
    auto it = j.find(f.name);
    if (it == j.end()) fail(f.name, "is missing");
    ++known;
    if (!it->is_number()) fail(f.name, "must be a number, got " + it->dump());
    cfg.*f.member = it->get<double>();
  }
  {
    auto it = j.find(kClassesKey);
    if (it == j.end()) fail(kClassesKey, "is missing");
    ++known;
    if (!it->is_array()) fail(kClassesKey, "must be an array of strings, got " + it->dump());
    cfg.classes.clear();
    for (const auto& c : *it) {
      if (!c.is_string()) fail(kClassesKey, "must be an array of strings, got element " + c.dump());
      cfg.classes.push_back(c.get<std::string>());
    }
  }
  {
    auto it = j.find(kLaneFrameKey);
    if (it == j.end()) {
      cfg.lane_frame = kLaneFrameAbsent;
    } else {
      ++known;
      if (!it->is_string()) fail(kLaneFrameKey, "must be a string, got " + it->dump());
      cfg.lane_frame = it->get<std::string>();
    }
  }
  {
    auto it = j.find(kLaneMaxWidthKey);
    if (it != j.end()) {
      ++known;
      if (!it->is_number()) fail(kLaneMaxWidthKey, "must be a number, got " + it->dump());
      cfg.lane_max_width = it->get<double>();
    }
  }
  if (known != j.size()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      bool found = it.key() == kClassesKey || it.key() == kLaneFrameKey || it.key() == kLaneMaxWidthKey;
      for (const auto& f : kIntFields) found = found || it.key() == f.name;
      for (const auto& f : kRealFields) found = found || it.key() == f.name;
      if (!found) fail(it.key(), "is not a model config key");
    }
  }
  cfg.validate();
  return cfg;
}

}  // namespace gohome
