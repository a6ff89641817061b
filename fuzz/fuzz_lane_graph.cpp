// libFuzzer harness: the map side of the scene conversion. Arbitrary lanelets (points from edge
// cases: NaN, infinities, 1e30, repeated points; links to absent, skipped or repeated ids) go
// through LaneGraph::build, then the lane queries and the featurizer with one agent among them,
// and the raster cells of every lane it finds, with lanelets kept whole or split into sub-lanes.
// Only InputError may escape the core.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "byte_reader.hpp"
#include "gohome/errors.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/input_check.hpp"
#include "gohome/lane_graph.hpp"

namespace {

gohome::Polyline polyline(gohome::fuzz::ByteReader& in, double x0, double y0) {
  gohome::Polyline line;
  const int n = in.small(7);
  double x = x0, y = y0;
  for (int k = 0; k < n; ++k) {
    if (in.small(8) == 0) {  // a point of its own, edge cases included
      line.emplace_back(in.number(100), in.number(100));
    } else {  // a step along the lane, as real maps have
      x += in.number(8);
      y += in.number(2);
      line.emplace_back(x, y);
    }
  }
  return line;
}

}  // namespace

// The default config, and one that splits every lanelet wider than 1 m into sub-lanes
// (lane_max_width), so that the split and its re-aimed links see the same edge cases.
gohome::ModelConfig split_config() {
  gohome::ModelConfig c;
  c.lane_max_width = 1.0;
  return c;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const gohome::ModelConfig whole_cfg, split_cfg = split_config();
  static const gohome::Featurizer whole_featurizer(whole_cfg), split_featurizer(split_cfg);
  gohome::fuzz::ByteReader in(data, size);
  std::vector<gohome::Lanelet> lanelets(static_cast<size_t>(in.small(9)));
  for (gohome::Lanelet& l : lanelets) {
    l.id = in.small(12);
    const double x0 = in.number(40), y0 = in.number(40);
    if (in.flag()) l.centerline = polyline(in, x0, y0);
    if (in.flag()) l.left_bound = polyline(in, x0, y0 + 1.75);
    if (in.flag()) l.right_bound = polyline(in, x0, y0 - 1.75);
    l.width = in.flag() ? in.number(4) : std::nan("");
    for (auto* links : {&l.predecessors, &l.successors, &l.left_neighbors, &l.right_neighbors})
      for (int k = in.small(3); k > 0; --k) links->push_back(in.small(14) - 1);
  }
  const bool split = in.flag();  // read after the lanelets: the corpus keeps its meaning
  const gohome::ModelConfig& cfg = split ? split_cfg : whole_cfg;
  const gohome::Featurizer& featurizer = split ? split_featurizer : whole_featurizer;
  const gohome::LaneGraph graph = gohome::LaneGraph::build(lanelets, cfg);
  const gohome::Vec2 query(in.number(40), in.number(40));
  const double d = graph.distance_to_nearest_lane(query);
  // Within the input bounds a lane is always at a finite distance (beyond them the squared
  // distance may overflow to inf, which callers read as "far from every lane": also true).
  const double bound = gohome::InputLimits::max_abs_coordinate;
  if (std::abs(query.x()) <= bound && std::abs(query.y()) <= bound && graph.empty() != std::isinf(d)) std::abort();

  gohome::Agent agent;
  agent.id = 1;
  for (int k = 0; k < cfg.hist_steps; ++k) {
    gohome::AgentState s;
    s.t = 0.1 * k;
    s.x = query.x() + 1.0 * k;
    s.y = query.y();
    s.vx = 10;
    agent.history.push_back(s);
  }
  gohome::Features features;
  gohome::RasterCells cells;
  try {
    featurizer.featurize(graph, {agent}, 0, 0.1 * (cfg.hist_steps - 1), features);
    std::vector<int> lanes;
    for (int k = 0; k < features.num_lanes; ++k) lanes.push_back(k);
    featurizer.raster_cells(graph, features, lanes.data(), static_cast<int>(lanes.size()), cells);
    for (Eigen::Index r = 0; r < static_cast<Eigen::Index>(features.num_lanes); ++r)
      if (!features.lane_points.row(r).allFinite()) std::abort();  // accepted lanes are finite
  } catch (const gohome::InputError&) {
  }
  return 0;
}
