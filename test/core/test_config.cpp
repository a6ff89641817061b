#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "gohome/config.hpp"
#include "gohome/errors.hpp"
#include "gohome/scene.hpp"

using gohome::ConfigError;
using gohome::ModelConfig;
using nlohmann::json;

namespace {

// A config whose every field differs from the defaults, so that a round trip that silently
// fell back to a default would be caught.
ModelConfig unusual_config() {
  ModelConfig c;
  c.channels = 32;
  c.num_heads = 2;
  c.hist_steps = 11;
  c.future_steps = 12;
  c.dt = 0.25;
  c.input_range = 100.5;
  c.max_lanes = 17;
  c.max_agents = 9;
  c.lane_points = 7;
  c.lane_split_length = 12.5;
  c.raster_length = 15.0;
  c.raster_width = 3.0;
  c.raster_resolution = 0.25;
  c.raster_channels = 5;
  c.cell_hidden = 11;
  c.heatmap_rows = 100;
  c.heatmap_cols = 120;
  c.heatmap_resolution = 0.75;
  c.heatmap_origin_x = -30.25;
  c.heatmap_origin_y = -41.0;
  c.top_k = 3;
  c.sampler_radius = 2.1;
  c.sampler_mean_shift_steps = 3;
  c.num_modes = 4;
  c.mlp_hidden = 33;
  c.feature_scale = 0.05;
  c.classes = {"vehicle", "cyclist"};
  return c;
}

// Expects `text` to be rejected with a message that names `key`.
void expect_config_error_naming(const std::string& text, const std::string& key) {
  try {
    ModelConfig::from_json(text);
    FAIL() << "accepted: " << text;
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'" + key + "'"), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Config, DefaultsValidate) { EXPECT_NO_THROW(ModelConfig().validate()); }

TEST(Config, RoundTripKeepsEveryField) {
  const ModelConfig a = unusual_config();
  const ModelConfig b = ModelConfig::from_json(a.to_json());
  EXPECT_EQ(b.format_version, a.format_version);
  EXPECT_EQ(b.channels, 32);
  EXPECT_EQ(b.num_heads, 2);
  EXPECT_EQ(b.hist_steps, 11);
  EXPECT_EQ(b.future_steps, 12);
  EXPECT_EQ(b.dt, 0.25);
  EXPECT_EQ(b.input_range, 100.5);
  EXPECT_EQ(b.max_lanes, 17);
  EXPECT_EQ(b.max_agents, 9);
  EXPECT_EQ(b.lane_points, 7);
  EXPECT_EQ(b.lane_split_length, 12.5);
  EXPECT_EQ(b.raster_length, 15.0);
  EXPECT_EQ(b.raster_width, 3.0);
  EXPECT_EQ(b.raster_resolution, 0.25);
  EXPECT_EQ(b.raster_channels, 5);
  EXPECT_EQ(b.cell_hidden, 11);
  EXPECT_EQ(b.heatmap_rows, 100);
  EXPECT_EQ(b.heatmap_cols, 120);
  EXPECT_EQ(b.heatmap_resolution, 0.75);
  EXPECT_EQ(b.heatmap_origin_x, -30.25);
  EXPECT_EQ(b.heatmap_origin_y, -41.0);
  EXPECT_EQ(b.top_k, 3);
  EXPECT_EQ(b.sampler_radius, 2.1);
  EXPECT_EQ(b.sampler_mean_shift_steps, 3);
  EXPECT_EQ(b.num_modes, 4);
  EXPECT_EQ(b.mlp_hidden, 33);
  EXPECT_EQ(b.feature_scale, 0.05);
  EXPECT_EQ(b.classes, (std::vector<std::string>{"vehicle", "cyclist"}));
  // Non-representable-in-short-decimal doubles survive too.
  ModelConfig c;
  c.dt = 1.0 / 30.0;
  EXPECT_EQ(ModelConfig::from_json(c.to_json()).dt, 1.0 / 30.0);
}

TEST(Config, JsonHasExactlyTheConfigKeys) {
  const json j = json::parse(ModelConfig().to_json());
  EXPECT_EQ(j.size(), 29u);  // the fields of ModelConfig, counted in config.hpp
  EXPECT_EQ(j.at("channels"), 64);
  EXPECT_EQ(j.at("classes"), json::array({"vehicle"}));
}

TEST(Config, MissingKeyIsNamed) {
  for (const char* key :
       {"channels", "dt", "classes", "format_version", "heatmap_origin_y", "sampler_mean_shift_steps"}) {
    json j = json::parse(ModelConfig().to_json());
    j.erase(key);
    expect_config_error_naming(j.dump(), key);
  }
}

TEST(Config, LaneFrameIsOptionalAndChecked) {
  json j = json::parse(ModelConfig().to_json());
  EXPECT_EQ(j.at("lane_frame"), "target");
  j["lane_frame"] = "lane";
  EXPECT_EQ(ModelConfig::from_json(j.dump()).lane_frame, "lane");
  j.erase("lane_frame");  // a file written before the key: the paper's target frame
  EXPECT_EQ(ModelConfig::from_json(j.dump()).lane_frame, "target");
  j["lane_frame"] = "world";
  expect_config_error_naming(j.dump(), "lane_frame");
  j["lane_frame"] = 1;
  expect_config_error_naming(j.dump(), "lane_frame");
}

TEST(Config, LaneMaxWidthIsOptionalWrittenOnlyWhenSetAndChecked) {
  json j = json::parse(ModelConfig().to_json());
  EXPECT_FALSE(j.contains("lane_max_width")) << "configs from before the key hash the same";
  EXPECT_EQ(ModelConfig::from_json(j.dump()).lane_max_width, 0.0);
  j["lane_max_width"] = 6.0;
  const ModelConfig c = ModelConfig::from_json(j.dump());
  EXPECT_EQ(c.lane_max_width, 6.0);
  EXPECT_EQ(json::parse(c.to_json()).at("lane_max_width"), 6.0);
  j["lane_max_width"] = 0.25;  // a sliver
  expect_config_error_naming(j.dump(), "lane_max_width");
  j["lane_max_width"] = "wide";
  expect_config_error_naming(j.dump(), "lane_max_width");
}

TEST(Config, UnknownKeyIsNamed) {
  json j = json::parse(ModelConfig().to_json());
  j["chanels"] = 64;
  expect_config_error_naming(j.dump(), "chanels");
}

TEST(Config, WrongTypeIsNamed) {
  const std::pair<const char*, json> cases[] = {
      {"channels", "64"},          // string for an integer
      {"channels", 64.5},          // fractional number for an integer
      {"max_lanes", true},         // bool
      {"dt", "0.1"},               // string for a number
      {"classes", "vehicle"},      // string for an array
      {"classes", json::array({1})},  // array of non-strings
      {"top_k", 1e12},             // out of int range
  };
  for (const auto& [key, value] : cases) {
    json j = json::parse(ModelConfig().to_json());
    j[key] = value;
    SCOPED_TRACE(std::string(key) + " = " + value.dump());
    expect_config_error_naming(j.dump(), key);
  }
}

TEST(Config, NotJsonOrNotObject) {
  EXPECT_THROW(ModelConfig::from_json("{"), ConfigError);
  EXPECT_THROW(ModelConfig::from_json("[1, 2]"), ConfigError);
}

TEST(Config, NumberOverflowInTheJsonIsAConfigError) {
  // Found by fuzz_config: the JSON parser reports it as out_of_range, not as a parse error.
  EXPECT_THROW(ModelConfig::from_json("{\"channels\": 6466666666666666666E6666}"), ConfigError);
}

TEST(Config, ValidateNamesTheInconsistentField) {
  auto expect_named = [](const ModelConfig& c, const std::string& key) {
    try {
      c.validate();
      FAIL() << "validated";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("'" + key + "'"), std::string::npos) << e.what();
    }
  };
  ModelConfig c;
  c.num_heads = 5;  // 64 % 5 != 0
  expect_named(c, "num_heads");
  c = ModelConfig();
  c.raster_length = 20.2;  // not a multiple of 0.5
  expect_named(c, "raster_length");
  c = ModelConfig();
  c.dt = 0;
  expect_named(c, "dt");
  c = ModelConfig();
  c.format_version = 2;
  expect_named(c, "format_version");
  c = ModelConfig();
  c.classes.clear();
  expect_named(c, "classes");
  for (int bad : {-1, gohome::kMaxMeanShiftSteps + 1}) {
    c = ModelConfig();
    c.sampler_mean_shift_steps = bad;
    expect_named(c, "sampler_mean_shift_steps");
  }
  // Sizes beyond ConfigLimits (a corrupt or crafted weights file) are named before anything
  // is allocated from them; the bound itself is accepted.
  struct Big {
    const char* key;
    void (*set)(ModelConfig&, long long);
    long long bound;
  };
  const Big bigs[] = {
      {"channels", [](ModelConfig& m, long long v) { m.channels = static_cast<int>(v); m.num_heads = 1; },
       gohome::ConfigLimits::max_width},
      {"future_steps", [](ModelConfig& m, long long v) { m.future_steps = static_cast<int>(v); },
       gohome::ConfigLimits::max_steps},
      {"max_lanes", [](ModelConfig& m, long long v) { m.max_lanes = static_cast<int>(v); }, gohome::ConfigLimits::max_lanes},
      {"max_agents", [](ModelConfig& m, long long v) { m.max_agents = static_cast<int>(v); },
       gohome::ConfigLimits::max_agents},
      {"num_modes", [](ModelConfig& m, long long v) { m.num_modes = static_cast<int>(v); }, gohome::ConfigLimits::max_modes},
      {"heatmap_rows", [](ModelConfig& m, long long v) { m.heatmap_rows = static_cast<int>(v); m.heatmap_cols = 2048; },
       2048},
      {"raster_length", [](ModelConfig& m, long long v) { m.raster_length = 0.5 * static_cast<double>(v); m.raster_width = 0.5 * 256; },
       gohome::ConfigLimits::max_raster_cells / 256},
  };
  for (const Big& b : bigs) {
    c = ModelConfig();
    b.set(c, b.bound);
    EXPECT_NO_THROW(c.validate()) << b.key << " at its bound";
    c = ModelConfig();
    b.set(c, b.bound + 1);
    expect_named(c, b.key);
  }
  c = ModelConfig();
  c.top_k = gohome::ConfigLimits::max_lanes + 1;
  expect_named(c, "top_k");
  c = ModelConfig();
  c.max_lanes = 3;  // top_k 20 above max_lanes ranks every lane: allowed
  EXPECT_NO_THROW(c.validate());

  // from_json validates too: a well-typed but inconsistent value is rejected, named.
  json j = json::parse(ModelConfig().to_json());
  j["lane_points"] = 1;
  expect_config_error_naming(j.dump(), "lane_points");
}

TEST(Scene, AgentClassStrings) {
  using gohome::AgentClass;
  for (AgentClass c : {AgentClass::Unknown, AgentClass::Vehicle, AgentClass::Pedestrian, AgentClass::Cyclist,
                       AgentClass::Motorcycle, AgentClass::Bus, AgentClass::Truck})
    EXPECT_EQ(gohome::agent_class_from_string(gohome::to_string(c)), c);
  EXPECT_STREQ(gohome::to_string(AgentClass::Pedestrian), "pedestrian");
  EXPECT_EQ(gohome::agent_class_from_string("Truck"), AgentClass::Truck);
  EXPECT_EQ(gohome::agent_class_from_string("tram"), AgentClass::Unknown);
}

TEST(Scene, Pose2Transforms) {
  const gohome::Pose2 pose{10.0, -2.0, M_PI / 2};  // facing world +y
  // A point 3 m north of the pose is 3 m ahead; 1 m west is 1 m to the left.
  const gohome::Vec2 l = pose.to_local(gohome::Vec2(9.0, 1.0));
  EXPECT_NEAR(l.x(), 3.0, 1e-12);
  EXPECT_NEAR(l.y(), 1.0, 1e-12);
  const gohome::Vec2 w = pose.to_world(l);
  EXPECT_NEAR(w.x(), 9.0, 1e-12);
  EXPECT_NEAR(w.y(), 1.0, 1e-12);
}
