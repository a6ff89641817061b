#pragma once
// A cartesian probability heatmap in the target frame, with its geometry and sparse support.
#include <cmath>
#include <cstdint>
#include <cstring>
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

// index() is called for every raster cell of every target: inline, and with a power-of-two
// resolution (the default 0.5 m) the division is a product by the exact reciprocal, which gives
// the same double for every input (both are x 2^-e, correctly rounded).
inline int HeatmapGeometry::index(double x, double y) const {
  uint64_t bits;
  std::memcpy(&bits, &resolution, sizeof bits);
  const uint64_t exponent = (bits >> 52) & 0x7ff;
  double fc, fr;
  if ((bits & ((uint64_t{1} << 52) - 1)) == 0 && exponent > 1 && exponent < 2045 && !(bits >> 63)) {
    const uint64_t inv_bits = (2046 - exponent) << 52;  // 2^-e for resolution 2^e, a normal double
    double inv;
    std::memcpy(&inv, &inv_bits, sizeof inv);
    fc = std::floor((x - origin_x) * inv);
    fr = std::floor((y - origin_y) * inv);
  } else {
    fc = std::floor((x - origin_x) / resolution);
    fr = std::floor((y - origin_y) / resolution);
  }
  // Written so that NaN fails every comparison and lands outside.
  if (!(fc >= 0 && fc < cols && fr >= 0 && fr < rows)) return -1;
  return static_cast<int>(fr) * cols + static_cast<int>(fc);
}

struct Heatmap {
  HeatmapGeometry geometry;
  std::vector<float> values;  // rows*cols, row-major; zero outside support
  std::vector<int> support;   // indices of pixels that may be non-zero, ascending, no duplicates
  void reset(const HeatmapGeometry& g);  // sizes values once; clears only the previous support
};

}  // namespace gohome
