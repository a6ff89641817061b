// HeatmapGeometry and Heatmap::reset.
#include "gohome/heatmap.hpp"

#include <cmath>

namespace gohome {

HeatmapGeometry HeatmapGeometry::from_config(const ModelConfig& cfg) {
  HeatmapGeometry g;
  g.rows = cfg.heatmap_rows;
  g.cols = cfg.heatmap_cols;
  g.resolution = cfg.heatmap_resolution;
  g.origin_x = cfg.heatmap_origin_x;
  g.origin_y = cfg.heatmap_origin_y;
  return g;
}

bool HeatmapGeometry::operator==(const HeatmapGeometry& o) const {
  return rows == o.rows && cols == o.cols && resolution == o.resolution &&
         origin_x == o.origin_x && origin_y == o.origin_y;
}

Vec2 HeatmapGeometry::center(int index) const {
  const int row = index / cols, col = index % cols;
  return Vec2(origin_x + (col + 0.5) * resolution, origin_y + (row + 0.5) * resolution);
}

void Heatmap::reset(const HeatmapGeometry& g) {
  const size_t n = static_cast<size_t>(g.rows) * static_cast<size_t>(g.cols);
  if (!(geometry == g) || values.size() != n) {
    values.assign(n, 0.0f);
  } else {
    for (int p : support) values[static_cast<size_t>(p)] = 0.0f;
  }
  geometry = g;
  support.clear();
}

}  // namespace gohome
