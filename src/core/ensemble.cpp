// Heatmap ensembling (the paper's weighted average of the heatmaps of several models).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "gohome/errors.hpp"
#include "gohome/ensemble.hpp"

namespace gohome {

namespace {

std::string describe(const HeatmapGeometry& g) {
  std::ostringstream s;
  s << g.rows << "x" << g.cols << " px, resolution " << g.resolution << ", origin ("
    << g.origin_x << ", " << g.origin_y << ")";
  return s.str();
}

}  // namespace

void ensemble_heatmaps(const std::vector<const Heatmap*>& maps, const std::vector<double>& weights,
                       Heatmap& out) {
  if (maps.empty()) throw InputError("ensemble_heatmaps: no heatmap given");
  if (weights.size() != maps.size())
    throw InputError("ensemble_heatmaps: " + std::to_string(weights.size()) + " weights for " +
                     std::to_string(maps.size()) + " heatmaps");
  for (size_t i = 0; i < maps.size(); ++i) {
    if (!maps[i]) throw InputError("ensemble_heatmaps: heatmap " + std::to_string(i) + " is null");
    if (maps[i] == &out)
      throw InputError("ensemble_heatmaps: heatmap " + std::to_string(i) + " is also the output");
  }
  const HeatmapGeometry geometry = maps[0]->geometry;
  const size_t num_pixels = static_cast<size_t>(geometry.rows) * geometry.cols;
  double total = 0;
  for (size_t i = 0; i < maps.size(); ++i) {
    if (!(maps[i]->geometry == geometry))
      throw InputError("ensemble_heatmaps: heatmap " + std::to_string(i) + " has geometry " +
                       describe(maps[i]->geometry) + ", heatmap 0 has " + describe(geometry));
    if (maps[i]->values.size() != num_pixels)
      throw InputError("ensemble_heatmaps: heatmap " + std::to_string(i) + " has " +
                       std::to_string(maps[i]->values.size()) + " values for " +
                       std::to_string(num_pixels) + " pixels");
    if (!(weights[i] >= 0) || !std::isfinite(weights[i]))
      throw InputError("ensemble_heatmaps: weight " + std::to_string(i) + " = " +
                       std::to_string(weights[i]) + " is negative or not finite");
    total += weights[i];
  }
  if (!(total > 0)) throw InputError("ensemble_heatmaps: the weights sum to 0");

  out.reset(geometry);
  for (const Heatmap* m : maps) out.support.insert(out.support.end(), m->support.begin(), m->support.end());
  std::sort(out.support.begin(), out.support.end());
  out.support.erase(std::unique(out.support.begin(), out.support.end()), out.support.end());
  if (!out.support.empty() &&
      (out.support.front() < 0 || static_cast<size_t>(out.support.back()) >= num_pixels)) {
    const int bad = out.support.front() < 0 ? out.support.front() : out.support.back();
    out.support.clear();  // values are still all zero
    throw InputError("ensemble_heatmaps: support index " + std::to_string(bad) +
                     " is outside [0, " + std::to_string(num_pixels) + ")");
  }
  // A pixel outside a map's support is 0 there, so summing each map over its own support gives
  // the weighted mean over the union.
  for (size_t i = 0; i < maps.size(); ++i) {
    const float w = static_cast<float>(weights[i] / total);
    const Heatmap& m = *maps[i];
    for (int p : m.support) out.values[p] += w * m.values[p];
  }
}

}  // namespace gohome
