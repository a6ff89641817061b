#pragma once
// A cartesian probability heatmap in the target frame, with its geometry and sparse support.
#include <cstdint>
#include <vector>

#include "gohome/config.hpp"
#include "gohome/scene.hpp"

namespace gohome {

struct HeatmapGeometry {
  int rows = 0, cols = 0;
  double resolution = 0, origin_x = 0, origin_y = 0;
  static HeatmapGeometry from_config(const ModelConfig& cfg);
  bool operator==(const HeatmapGeometry& o) const;
  int index(double x, double y) const;  // -1 outside
  Vec2 center(int index) const;
};

struct Heatmap {
  HeatmapGeometry geometry;
  std::vector<float> values;  // rows*cols, row-major; zero outside support
  std::vector<int> support;   // indices of pixels that may be non-zero, ascending, no duplicates
  void reset(const HeatmapGeometry& g);  // sizes values once; clears only the previous support
};

}  // namespace gohome
