#pragma once
// Procedural scenes for tests, benchmarks, the demo and training smoke tests. The project ships
// no recorded data; everything it bundles is generated here.
#include <cstdint>
#include <string>
#include <vector>

#include "gohome/scene.hpp"

namespace gohome::synthetic {

enum class Layout { StraightRoad, Curve, Intersection4, IntersectionT, Merge, Roundabout };
const char* to_string(Layout l);
Layout layout_from_string(const std::string& s);  // throws InputError

struct Options {
  Layout layout = Layout::Intersection4;
  uint64_t seed = 0;
  int num_agents = 10;
  double duration = 8.0;   // seconds of recorded tracks
  double dt = 0.1;
  double position_noise = 0.05;  // m, std
  int num_pedestrians = 0;       // walkers beside the outer lanes, in addition to num_agents
  double current_time = 0.9;     // Scene::current_time of the result (1 s of history at 10 Hz)
};

// A scene whose agents carry full tracks over [0, duration] (history and future): lanes in the
// world frame, agents following lane paths with plausible speed profiles and noise.
Scene generate(const Options& opt);

// A large grid of 4-way intersections (benchmarks at and beyond the paper's ~140 lanelets).
Scene generate_grid(int blocks_x, int blocks_y, int num_agents, uint64_t seed);
// The same with every agent option (opt.layout is ignored).
Scene generate_grid(int blocks_x, int blocks_y, const Options& opt);

// Writers in the formats the readers take: lanelet2 OSM (lat/lon by the inverse of the
// INTERACTION UTM projection at origin (0, 0)), and an INTERACTION-style track CSV.
void write_lanelet2_osm(const std::string& path, const std::vector<Lanelet>& lanelets);
void write_interaction_csv(const std::string& path, const std::vector<Agent>& agents);

}  // namespace gohome::synthetic
