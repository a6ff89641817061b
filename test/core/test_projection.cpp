#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <map>
#include <new>
#include <random>
#include <set>

#include "gohome/featurizer.hpp"
#include "gohome/heatmap.hpp"
#include "gohome/lane_graph.hpp"
#include "gohome/projection.hpp"

#include "allocation_counter.hpp"

using gohome::Agent;
using gohome::AgentState;
using gohome::Features;
using gohome::Featurizer;
using gohome::Lanelet;
using gohome::LaneGraph;
using gohome::ModelConfig;
using gohome::RasterCells;
using gohome::SparseImage;
using gohome::Vec2;

namespace {

Agent standing(int64_t id, double x, double y, double yaw) {
  Agent a;
  a.id = id;
  for (int k = 0; k <= 10; ++k) {
    AgentState s;
    s.t = 0.1 * k;
    s.x = x;
    s.y = y;
    s.yaw = yaw;
    a.history.push_back(s);
  }
  return a;
}

// Feature lane slot holding graph piece q.
int slot_of(const Features& f, int q) {
  for (int l = 0; l < f.num_lanes; ++l)
    if (f.lane_piece[l] == q) return l;
  return -1;
}

}  // namespace

TEST(Projection, StraightLaneCellsLandOnHandComputedPixels) {
  ModelConfig cfg;  // raster 40 x 8 cells of 0.5 m, heatmap 384 x 384 of 0.5 m from (-96, -96)
  // Lanelet starting at the target, along its heading (yaw 0.3), 40 m, width 3 -> 4 pieces.
  const double yaw = 0.3;
  const Vec2 p0(50, 20), dir(std::cos(yaw), std::sin(yaw));
  Lanelet l;
  l.id = 1;
  l.centerline = {p0, p0 + 40 * dir};
  l.width = 3.0;
  const LaneGraph g = LaneGraph::build({l}, cfg);
  Featurizer fz(cfg);
  Features f;
  fz.featurize(g, {standing(1, p0.x(), p0.y(), yaw)}, 0, 1.0, f);
  const int lane = slot_of(f, 0);
  ASSERT_GE(lane, 0);
  RasterCells rc;
  fz.raster_cells(g, f, &lane, 1, rc);
  ASSERT_EQ(rc.num_lanes, 1);
  const int h = 40, w = 8;
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < w; ++j) {
      SCOPED_TRACE(testing::Message() << "cell " << i << "," << j);
      const int c = i * w + j;
      // In the target frame the cell is at (s_i, d_j) = ((i+.5)*.5, -2+(j+.5)*.5):
      // col = floor((s_i + 96)/0.5) = 192 + i, row = floor((d_j + 96)/0.5) = 188 + j.
      EXPECT_EQ(rc.pixel[c], (188 + j) * 384 + 192 + i);
      const float* v = rc.geom.row(c).data();
      EXPECT_NEAR(v[0], (i + 0.5) * 0.5 * 0.1, 1e-5);
      EXPECT_NEAR(v[1], (-2 + (j + 0.5) * 0.5) * 0.1, 1e-5);
      EXPECT_NEAR(v[2], 1.0, 1e-6);
      EXPECT_NEAR(v[3], 0.0, 1e-6);
      EXPECT_NEAR(v[4], 0.0, 1e-9);
      // Piece is 10 m long: rows with s_i <= 10 (i <= 19); |d| <= 1.5: j = 1..6.
      EXPECT_EQ(v[5], (i <= 19 && j >= 1 && j <= 6) ? 1.0f : 0.0f);
    }
  // pixel_index / pixel_center agree with the same formulas.
  EXPECT_EQ(fz.pixel_index(-96.0, -96.0), 0);
  EXPECT_EQ(fz.pixel_index(-95.49, -95.99), 1);    // col 1
  EXPECT_EQ(fz.pixel_index(-95.99, -95.49), 384);  // row 1
  EXPECT_EQ(fz.pixel_index(95.99, 95.99), 384 * 384 - 1);
  EXPECT_EQ(fz.pixel_index(96.0, 0.0), -1);
  EXPECT_EQ(fz.pixel_index(0.0, -96.01), -1);
  EXPECT_EQ(fz.pixel_index(std::nan(""), 0.0), -1);
  const Vec2 c = fz.pixel_center(385);  // row 1, col 1
  EXPECT_DOUBLE_EQ(c.x(), -95.25);
  EXPECT_DOUBLE_EQ(c.y(), -95.25);
}

TEST(Projection, CurvedLaneFollowsAnalyticArc) {
  ModelConfig cfg;
  // Left-turning arc of radius 30 around (0, 30), from the origin heading +x, 90 degrees,
  // sampled every degree. The target stands at the origin heading +x, so world = target frame.
  const double R = 30.0;
  Lanelet l;
  l.id = 1;
  for (int deg = 0; deg <= 90; ++deg) {
    const double a = deg * M_PI / 180;
    l.centerline.emplace_back(R * std::sin(a), R - R * std::cos(a));
  }
  l.width = 3.5;
  const LaneGraph g = LaneGraph::build({l}, cfg);
  ASSERT_EQ(g.pieces().size(), 5u);  // 47.1 m -> round(4.71) = 5
  Featurizer fz(cfg);
  Features f;
  fz.featurize(g, {standing(1, 0, 0, 0)}, 0, 1.0, f);
  const int lane = slot_of(f, 0);
  ASSERT_GE(lane, 0);
  RasterCells rc;
  fz.raster_cells(g, f, &lane, 1, rc);
  int compared = 0;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 8; ++j) {
      SCOPED_TRACE(testing::Message() << "cell " << i << "," << j);
      const int c = i * 8 + j;
      const double s = (i + 0.5) * 0.5, d = -2 + (j + 0.5) * 0.5, th = s / R;
      const double x = (R - d) * std::sin(th), y = R - (R - d) * std::cos(th);
      const float* v = rc.geom.row(c).data();
      // The polyline's chords deviate from the arc by < 1.2 mm; the headings interpolated between
      // segment midpoints are exact on a regular polygon (but for the first half segment).
      EXPECT_NEAR(v[0] / 0.1, x, 0.005);
      EXPECT_NEAR(v[1] / 0.1, y, 0.005);
      EXPECT_NEAR(v[2], std::cos(th), 1e-3);
      EXPECT_NEAR(v[3], std::sin(th), 1e-3);
      EXPECT_NEAR(v[4], 1.0 / R, 1e-4);
      // Pixel of the analytic point, where it is clear of a pixel edge.
      const double fx = (x + 96) / 0.5, fy = (y + 96) / 0.5;
      const double margin = 0.01 / 0.5;
      if (std::abs(fx - std::round(fx)) > margin && std::abs(fy - std::round(fy)) > margin) {
        EXPECT_EQ(rc.pixel[c], static_cast<int>(std::floor(fy)) * 384 + static_cast<int>(std::floor(fx)));
        ++compared;
      }
    }
  EXPECT_GT(compared, 200);  // of 320
}

TEST(Projection, OverlappingRastersAreAveraged) {
  ModelConfig cfg;
  // Pieces 0 and 1 of a straight lane: piece 0's rows 20..39 lie exactly on piece 1's rows 0..19.
  Lanelet l;
  l.id = 1;
  l.centerline = {{0, 0}, {40, 0}};
  l.width = 3.5;
  const LaneGraph g = LaneGraph::build({l}, cfg);
  Featurizer fz(cfg);
  Features f;
  fz.featurize(g, {standing(1, 0, 0, 0)}, 0, 1.0, f);
  const int lanes[2] = {slot_of(f, 0), slot_of(f, 1)};
  RasterCells rc;
  fz.raster_cells(g, f, lanes, 2, rc);
  const int n = 320;
  for (int c = 0; c < 20 * 8; ++c) ASSERT_EQ(rc.pixel[20 * 8 + c], rc.pixel[n + c]);

  // Two channels: lane A carries (1, 10), lane B (3, 30).
  std::vector<float> values(2 * n * 2);
  for (int c = 0; c < n; ++c) {
    values[c * 2] = 1;
    values[c * 2 + 1] = 10;
    values[(n + c) * 2] = 3;
    values[(n + c) * 2 + 1] = 30;
  }
  SparseImage img;
  img.reset(cfg.heatmap_pixels(), 2);
  img.scatter_add(rc.pixel.data(), values.data(), n, 2);                  // lane A
  img.scatter_add(rc.pixel.data() + n, values.data() + 2 * n, n, 2);      // lane B
  img.finalize_mean();
  EXPECT_EQ(img.touched().size(), 60u * 8);  // 60 distinct rows of 8 pixels
  EXPECT_TRUE(std::is_sorted(img.touched().begin(), img.touched().end()));
  for (int c = 0; c < n; ++c) {
    const int pa = rc.pixel[c], pb = rc.pixel[n + c];
    if (c >= 160) {  // overlap
      EXPECT_FLOAT_EQ(img.at(pa)[0], 2.0f);
      EXPECT_FLOAT_EQ(img.at(pa)[1], 20.0f);
      EXPECT_EQ(img.count(pa), 2.0f);
    } else {
      EXPECT_FLOAT_EQ(img.at(pa)[0], 1.0f);
      EXPECT_EQ(img.count(pa), 1.0f);
    }
    if (c >= 160) {  // lane B alone
      EXPECT_FLOAT_EQ(img.at(pb)[0], 3.0f);
      EXPECT_FLOAT_EQ(img.at(pb)[1], 30.0f);
      EXPECT_EQ(img.count(pb), 1.0f);
    }
  }
  // Gather: each lane reads its own value where alone, the mean where they overlap.
  std::vector<float> back(2 * n * 2, -1.0f);
  img.gather(rc.pixel.data(), 2 * n, back.data(), 2);
  for (int c = 0; c < n; ++c) {
    EXPECT_FLOAT_EQ(back[c * 2], c < 160 ? 1.0f : 2.0f);
    EXPECT_FLOAT_EQ(back[(n + c) * 2], c < 160 ? 2.0f : 3.0f);
    EXPECT_FLOAT_EQ(back[(n + c) * 2 + 1], c < 160 ? 20.0f : 30.0f);
  }

  // Reset clears what was touched; no allocation on the second reset of the same size.
  g_allocations = 0;
  g_counting = true;
  img.reset(cfg.heatmap_pixels(), 2);
  img.scatter_add(rc.pixel.data(), values.data(), n, 2);
  img.finalize_mean();
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(img.touched().size(), 40u * 8);
  EXPECT_EQ(img.count(rc.pixel[n + 319]), 0.0f);  // B's far end, touched only before the reset
  EXPECT_EQ(img.at(rc.pixel[n + 319])[0], 0.0f);
  EXPECT_FLOAT_EQ(img.at(rc.pixel[200])[0], 1.0f);  // formerly overlapped, now only A
}

TEST(Projection, CellsOutsideTheImageAreDropped) {
  ModelConfig cfg;
  cfg.heatmap_rows = cfg.heatmap_cols = 100;  // [-25, 25) m
  cfg.heatmap_origin_x = cfg.heatmap_origin_y = -25.0;
  // A lane starting 15 m ahead of the target: cells at x = 15 + s_i leave the image at i >= 20.
  Lanelet l;
  l.id = 1;
  l.centerline = {{15, 0}, {55, 0}};
  l.width = 3.5;
  const LaneGraph g = LaneGraph::build({l}, cfg);
  Featurizer fz(cfg);
  Features f;
  fz.featurize(g, {standing(1, 0, 0, 0)}, 0, 1.0, f);
  const int lane = slot_of(f, 0);
  RasterCells rc;
  fz.raster_cells(g, f, &lane, 1, rc);
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 8; ++j) {
      const int c = i * 8 + j;
      if (i >= 20) {
        EXPECT_EQ(rc.pixel[c], -1) << i;
      } else {
        // col = floor((15 + s_i + 25)/0.5) = 80 + i; row = floor((d_j + 25)/0.5) = 46 + j.
        EXPECT_EQ(rc.pixel[c], (46 + j) * 100 + 80 + i) << i;
      }
    }
  std::vector<float> ones(320, 1.0f);
  SparseImage img;
  img.reset(cfg.heatmap_pixels(), 1);
  img.scatter_add(rc.pixel.data(), ones.data(), 320, 1);
  img.finalize_mean();
  EXPECT_EQ(img.touched().size(), 160u);
  float total = 0;
  for (int p : img.touched()) total += img.count(p);
  EXPECT_EQ(total, 160.0f);
  std::vector<float> back(320, -1.0f);
  img.gather(rc.pixel.data(), 320, back.data(), 1);
  for (int c = 0; c < 320; ++c) EXPECT_EQ(back[c], c < 160 ? 1.0f : 0.0f);
}

TEST(Heatmap, ResetClearsOnlyTheSupportAndKeepsTheBuffer) {
  ModelConfig cfg;
  const auto geo = gohome::HeatmapGeometry::from_config(cfg);
  gohome::Heatmap hm;
  hm.reset(geo);
  ASSERT_EQ(hm.values.size(), 384u * 384);
  hm.values[5] = 0.5f;
  hm.values[700] = 0.25f;
  hm.support = {5, 700};
  const float* data = hm.values.data();
  hm.reset(geo);
  EXPECT_EQ(hm.values.data(), data);
  EXPECT_EQ(hm.values[5], 0.0f);
  EXPECT_EQ(hm.values[700], 0.0f);
  EXPECT_TRUE(hm.support.empty());
  EXPECT_EQ(geo.index(-95.75, -96.0 + 0.5 * 3 + 0.1), 3 * 384 + 0);
  auto other = geo;
  other.rows = 10;
  EXPECT_FALSE(other == geo);
  hm.reset(other);
  EXPECT_EQ(hm.values.size(), 10u * 384);
}

// index() takes a product by the exact reciprocal for power-of-two resolutions: the pixel must be
// the one of the plain formula, floor((x - origin) / resolution), for every input, including
// points on and next to pixel edges, far outside, NaN and inf, and for other resolutions too.
TEST(Projection, PixelIndexEqualsTheDivisionFormulaAtEveryResolution) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const double res : {0.5, 0.25, 1.0, 2.0, 0.125, 0.3, 0.7, 1.5, 1e-3}) {
    gohome::HeatmapGeometry g;
    g.rows = 200;
    g.cols = 300;
    g.resolution = res;
    g.origin_x = -0.5 * g.cols * res + 0.1 * res;
    g.origin_y = -0.5 * g.rows * res - 0.37 * res;
    const auto plain = [&](double x, double y) {
      const double fc = std::floor((x - g.origin_x) / g.resolution);
      const double fr = std::floor((y - g.origin_y) / g.resolution);
      if (!(fc >= 0 && fc < g.cols && fr >= 0 && fr < g.rows)) return -1;
      return static_cast<int>(fr) * g.cols + static_cast<int>(fc);
    };
    int inside = 0;
    for (int i = 0; i < 20000; ++i) {
      double x = u(rng) * 0.6 * g.cols * res, y = u(rng) * 0.6 * g.rows * res;
      if (i % 4 == 1) x = g.origin_x + std::round(x / res) * res;  // on an edge
      if (i % 4 == 2) y = std::nextafter(g.origin_y + std::round(y / res) * res, -1e9);  // just below one
      if (i % 4 == 3) x = std::nextafter(g.origin_x + std::round(x / res) * res, -1e9);
      const int got = g.index(x, y);
      ASSERT_EQ(got, plain(x, y)) << "res " << res << " at (" << x << ", " << y << ")";
      inside += got >= 0;
    }
    EXPECT_GT(inside, 5000) << res;  // most points inside: the test covers the image, not just -1
    for (const double bad : {std::nan(""), double{INFINITY}, -double{INFINITY}, 1e300, -1e300}) {
      EXPECT_EQ(g.index(bad, 0.0), -1);
      EXPECT_EQ(g.index(0.0, bad), -1);
    }
  }
}

// scatter_add with cell slots, for 8 and 16 channels (one vector a cell) and a width without a fixed
// path, against sums kept in a std::map: every cell's slot is its pixel's, each slot names its
// pixel, cells outside the image get -1, and the means, counts and ascending touched list follow.
TEST(Projection, ScatterWithCellSlotsMatchesAMapReference) {
  std::mt19937 rng(23);
  const int num_pixels = 500;
  std::uniform_int_distribution<int> pick(-20, num_pixels + 20);  // some outside on both sides
  for (const int channels : {8, 16, 3}) {
    const int n = 900, stride = channels + 2;
    std::vector<int32_t> pixel(n);
    for (auto& p : pixel) p = pick(rng) % 200 * 3 - 40;  // clustered: many cells share a pixel
    std::vector<float> values(static_cast<size_t>(n) * stride);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (float& v : values) v = u(rng);
    std::map<int, std::vector<double>> sum;
    std::map<int, int> count;
    for (int i = 0; i < n; ++i) {
      if (pixel[i] < 0 || pixel[i] >= num_pixels) continue;
      auto& s = sum[pixel[i]];
      s.resize(channels, 0.0);
      for (int c = 0; c < channels; ++c) s[c] += values[static_cast<size_t>(i) * stride + c];
      ++count[pixel[i]];
    }
    SparseImage img;
    img.reset(num_pixels, channels);
    std::vector<int32_t> slot(n, 12345);
    img.scatter_add(pixel.data(), values.data(), n, stride, slot.data());
    ASSERT_EQ(img.num_slots(), static_cast<int>(sum.size()));
    for (int i = 0; i < n; ++i) {
      if (pixel[i] < 0 || pixel[i] >= num_pixels) {
        EXPECT_EQ(slot[i], -1) << "cell " << i << " at pixel " << pixel[i];
        continue;
      }
      ASSERT_EQ(slot[i], img.slot(pixel[i]));
      EXPECT_EQ(img.slot_pixel(slot[i]), pixel[i]);
    }
    img.finalize_mean();
    std::vector<int> want_touched;
    for (const auto& [p, s] : sum) {
      want_touched.push_back(p);
      ASSERT_EQ(img.count(p), static_cast<float>(count[p]));
      for (int c = 0; c < channels; ++c) EXPECT_NEAR(img.at(p)[c], s[c] / count[p], 1e-5) << channels;
      EXPECT_EQ(img.slot_pixel(img.slot(p)), p);  // kept through the sort of touched()
    }
    EXPECT_EQ(img.touched(), want_touched);
  }
}
