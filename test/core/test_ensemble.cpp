// ensemble_heatmaps: weighted mean over the union of supports, geometry checks.
#include <gtest/gtest.h>

#include <vector>

#include "gohome/ensemble.hpp"
#include "gohome/errors.hpp"
#include "gohome/heatmap.hpp"

namespace {

using gohome::Heatmap;
using gohome::HeatmapGeometry;

HeatmapGeometry geometry() {
  HeatmapGeometry g;
  g.rows = 4;
  g.cols = 5;
  g.resolution = 0.5;
  g.origin_x = -1.0;
  g.origin_y = -1.0;
  return g;
}

Heatmap make(const HeatmapGeometry& g, std::vector<std::pair<int, float>> px) {
  Heatmap h;
  h.reset(g);
  for (auto [p, v] : px) {
    h.values[p] = v;
    h.support.push_back(p);
  }
  return h;
}

TEST(EnsembleHeatmaps, WeightedMeanOverTheUnionOfSupports) {
  const auto g = geometry();
  const Heatmap a = make(g, {{1, 0.4f}, {3, 0.8f}});
  const Heatmap b = make(g, {{3, 0.2f}, {7, 0.6f}});
  Heatmap out;
  gohome::ensemble_heatmaps({&a, &b}, {1.0, 3.0}, out);  // normalised to 0.25, 0.75
  EXPECT_EQ(out.geometry, g);
  EXPECT_EQ(out.support, (std::vector<int>{1, 3, 7}));
  ASSERT_EQ(out.values.size(), 20u);
  EXPECT_NEAR(out.values[1], 0.25 * 0.4, 1e-7);
  EXPECT_NEAR(out.values[3], 0.25 * 0.8 + 0.75 * 0.2, 1e-7);
  EXPECT_NEAR(out.values[7], 0.75 * 0.6, 1e-7);
  double rest = 0;
  for (int p = 0; p < 20; ++p)
    if (p != 1 && p != 3 && p != 7) rest += out.values[p];
  EXPECT_EQ(rest, 0.0);

  // Reusing the output clears what the previous call wrote.
  const Heatmap c = make(g, {{10, 1.0f}});
  gohome::ensemble_heatmaps({&c}, {2.0}, out);
  EXPECT_EQ(out.support, (std::vector<int>{10}));
  EXPECT_FLOAT_EQ(out.values[10], 1.0f);
  EXPECT_EQ(out.values[1], 0.f);
  EXPECT_EQ(out.values[3], 0.f);
  EXPECT_EQ(out.values[7], 0.f);
}

TEST(EnsembleHeatmaps, IdenticalMapsGiveTheMap) {
  const auto g = geometry();
  const Heatmap a = make(g, {{0, 0.3f}, {19, 0.9f}});
  Heatmap out;
  gohome::ensemble_heatmaps({&a, &a, &a}, {0.2, 0.5, 0.3}, out);
  EXPECT_EQ(out.support, a.support);
  EXPECT_NEAR(out.values[0], 0.3, 1e-7);
  EXPECT_NEAR(out.values[19], 0.9, 1e-7);
}

TEST(EnsembleHeatmaps, MismatchedGeometryThrows) {
  const auto g = geometry();
  auto g2 = g;
  g2.rows = 5;
  auto g3 = g;
  g3.origin_x = 0.0;
  auto g4 = g;
  g4.resolution = 0.25;
  const Heatmap a = make(g, {{1, 0.4f}});
  Heatmap out;
  for (const auto& other : {g2, g3, g4}) {
    const Heatmap b = make(other, {{2, 0.5f}});
    EXPECT_THROW(gohome::ensemble_heatmaps({&a, &b}, {1.0, 1.0}, out), gohome::InputError);
  }
}

TEST(EnsembleHeatmaps, BadWeightsThrow) {
  const auto g = geometry();
  const Heatmap a = make(g, {{1, 0.4f}});
  Heatmap out;
  EXPECT_THROW(gohome::ensemble_heatmaps({&a, &a}, {1.0}, out), gohome::InputError);
  EXPECT_THROW(gohome::ensemble_heatmaps({&a, &a}, {0.0, 0.0}, out), gohome::InputError);
  EXPECT_THROW(gohome::ensemble_heatmaps({&a, &a}, {1.0, -0.5}, out), gohome::InputError);
  EXPECT_THROW(gohome::ensemble_heatmaps({}, {}, out), gohome::InputError);
}

}  // namespace
