#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "gohome/config.hpp"
#include "gohome/errors.hpp"
#include "gohome/lane_graph.hpp"

#include "scene_helpers.hpp"

using gohome::Lanelet;
using gohome::LaneGraph;
using gohome::ModelConfig;
using gohome::Vec2;

namespace {

using gohome_test::straight;

size_t count_containing(const std::vector<std::string>& warnings, const std::string& a, const std::string& b = "") {
  return std::count_if(warnings.begin(), warnings.end(), [&](const std::string& w) {
    return w.find(a) != std::string::npos && w.find(b) != std::string::npos;
  });
}

}  // namespace

TEST(LaneGraph, BadLaneletsAreSkippedWithOneWarningEach) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Lanelet> ls;
  ls.push_back(straight(1, {0, 0}, {20, 0}, 3.5));
  ls[0].successors = {2, 99, 3};  // 2 skipped, 99 unknown, 3 fine
  ls[0].left_neighbors = {4};     // skipped (no width)
  Lanelet one_point;
  one_point.id = 2;
  one_point.centerline = {{20, 0}};
  one_point.width = 3.5;
  ls.push_back(one_point);
  ls.push_back(straight(3, {20, 0}, {40, 0}, 3.5));
  ls.push_back(straight(4, {0, 3.5}, {20, 3.5}, nan));  // no bounds, no width
  ls.push_back(straight(5, {0, 7}, {nan, 7}, 3.5));
  Lanelet inf_bound = straight(6, {0, 10}, {20, 10}, 3.5);
  inf_bound.left_bound = {{0, 12}, {std::numeric_limits<double>::infinity(), 12}};
  ls.push_back(inf_bound);
  ls.push_back(straight(7, {5, 5}, {5, 5}, 3.5));  // zero length
  ls.push_back(straight(3, {100, 0}, {140, 0}, 3.5));  // duplicate id
  ls.push_back(straight(8, {0, 20}, {2e7, 20}, 3.5));  // finite, but no map spans 20 000 km
  // Within the coordinate bound, but 30 km long: resampled every 0.5 m it would be 60 000 points
  // per bound (found by fuzz_lane_graph as gigabytes from a few such lanelets).
  Lanelet long_bounds;
  long_bounds.id = 9;
  long_bounds.left_bound = {{0, 30}, {3e4, 30}};
  long_bounds.right_bound = {{0, 27}, {3e4, 27}};
  ls.push_back(long_bounds);
  ls.push_back(straight(10, {0, 40}, {20, 40}, 4e217));  // no bounds, an absurd width attribute

  const LaneGraph g = LaneGraph::build(ls, ModelConfig());
  const auto& w = g.warnings();
  for (const auto& s : w) std::cout << "  warning: " << s << "\n";
  EXPECT_EQ(count_containing(w, "lanelet 2 skipped", "fewer than 2"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 4 skipped", "no width"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 5 skipped", "non-finite"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 6 skipped", "left_bound"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 7 skipped", "zero length"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 8 skipped", "coordinate beyond 1e+07 m in centerline"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 9 skipped", "left_bound longer than 20000 m"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 10 skipped", "above 100 m"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 3", "duplicate"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 1: successor 99", "unknown"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 1: successor 2", "skipped"), 1u);
  EXPECT_EQ(count_containing(w, "lanelet 1: left neighbour 4", "skipped"), 1u);
  EXPECT_EQ(w.size(), 12u);

  // Lanelets 1 and 3 (first occurrence, at x 20..40) remain: 2 pieces each.
  ASSERT_EQ(g.pieces().size(), 4u);
  EXPECT_EQ(g.pieces()[0].lanelet_id, 1);
  EXPECT_EQ(g.pieces()[2].lanelet_id, 3);
  EXPECT_NEAR(g.pieces()[2].points(0, 0), 20.0, 1e-12);  // not the duplicate at x=100
  // 1 -> 3 is kept, the dropped links leave nothing behind.
  EXPECT_EQ(g.pieces()[1].relations[gohome::kSucc], std::vector<int>{2});
  EXPECT_EQ(g.pieces()[2].relations[gohome::kPred], std::vector<int>{});  // 3 lists no predecessor
  EXPECT_TRUE(g.pieces()[0].relations[gohome::kLeft].empty());
}

TEST(LaneGraph, EmptyCenterlineUsesMeanOfBounds) {
  Lanelet l;
  l.id = 8;
  // Left bound at y=+2 (3 points), right bound at y=-1 (5 points), both x 0..20.
  l.left_bound = {{0, 2}, {10, 2}, {20, 2}};
  l.right_bound = {{0, -1}, {5, -1}, {10, -1}, {15, -1}, {20, -1}};
  ModelConfig cfg;
  cfg.lane_split_length = 20.0;
  const LaneGraph g = LaneGraph::build({l}, cfg);
  ASSERT_EQ(g.pieces().size(), 1u);
  const auto& p = g.pieces()[0];
  EXPECT_NEAR(p.length, 20.0, 1e-9);
  for (int k = 0; k < cfg.lane_points; ++k) {
    EXPECT_NEAR(p.points(k, 0), 20.0 * k / (cfg.lane_points - 1), 1e-9);
    EXPECT_NEAR(p.points(k, 1), 0.5, 1e-9);
    EXPECT_NEAR(p.widths[k], 3.0, 1e-9);  // 1.5 to each bound
    EXPECT_NEAR(p.tangents(k, 0), 1.0, 1e-12);
  }
  // The outline follows the bounds.
  EXPECT_EQ(g.pieces_containing(Vec2(10, 1.9)), std::vector<int>{0});
  EXPECT_EQ(g.pieces_containing(Vec2(10, -0.9)), std::vector<int>{0});
  EXPECT_TRUE(g.pieces_containing(Vec2(10, 2.1)).empty());
  EXPECT_TRUE(g.pieces_containing(Vec2(10, -1.1)).empty());
}

// Independent check: the bounds of a quarter annulus (radii 48 and 52 about the origin, a point
// every degree). Paired points at the same fraction of each arc lie on one ray, so the mean is on
// the radius-50 arc and the paired distance is 4 m; the point count follows the longer bound at
// 0.5 m (164 points, more than the bounds' 91).
TEST(CenterlineFromBounds, MeanOfArcsIsTheMiddleArc) {
  gohome::Polyline left, right;
  for (int k = 0; k <= 90; ++k) {
    const double a = gohome::kPi / 2 * k / 90.0;
    left.emplace_back(48 * std::cos(a), 48 * std::sin(a));
    right.emplace_back(52 * std::cos(a), 52 * std::sin(a));
  }
  const auto c = gohome::centerline_from_bounds(left, right);
  double right_length = 0;
  for (size_t k = 1; k < right.size(); ++k) right_length += (right[k] - right[k - 1]).norm();
  ASSERT_EQ(c.centerline.size(), static_cast<size_t>(std::ceil(right_length / 0.5)) + 1);
  for (const auto& p : c.centerline) EXPECT_NEAR(p.norm(), 50.0, 2.5e-3);  // chords: 50 (1 - cos 0.5 deg)
  EXPECT_NEAR(c.centerline.front().x(), 50.0, 1e-9);
  EXPECT_NEAR(c.centerline.back().y(), 50.0, 1e-9);
  EXPECT_NEAR(c.width, 4.0, 2e-4);  // paired points on the chords: within 4 (1 - cos 0.5 deg)
}

TEST(CenterlineFromBounds, DegenerateOrNonFiniteBoundsGiveNoCenterline) {
  const gohome::Polyline good = {{0, 2}, {10, 2}};
  const gohome::Polyline one_point = {{0, -1}, {0, -1}};  // 2 points, 1 distinct
  const gohome::Polyline with_nan = {{0, -1}, {std::nan(""), -1}};
  EXPECT_TRUE(gohome::centerline_from_bounds(good, one_point).centerline.empty());
  EXPECT_TRUE(gohome::centerline_from_bounds(with_nan, good).centerline.empty());
  EXPECT_TRUE(gohome::centerline_from_bounds(good, {}).centerline.empty());
  // The lane graph then names the bound, not a centerline it never received.
  Lanelet l;
  l.id = 3;
  l.left_bound = good;
  l.right_bound = with_nan;
  const LaneGraph g = LaneGraph::build({l}, ModelConfig{});
  EXPECT_TRUE(g.empty());
  EXPECT_EQ(count_containing(g.warnings(), "lanelet 3", "non-finite coordinate in right_bound"), 1u);
}

TEST(CenterlineFromBounds, FiniteBoundsWithAnInfiniteLengthGiveNoCenterline) {
  // Every coordinate is finite, but the length and the midpoints overflow to inf (and then NaN).
  const gohome::Polyline left = {{-1.5e308, 0}, {1.5e308, 0}}, right = {{-1.5e308, 3}, {1.5e308, 3}};
  const auto c = gohome::centerline_from_bounds(left, right);
  EXPECT_TRUE(c.centerline.empty());
  EXPECT_EQ(c.width, 0.0);
}

TEST(CenterlineFromBounds, OverlongBoundsAreNotResampledByLength) {
  const gohome::Polyline left = {{0, 0}, {1e7, 0}}, right = {{0, 3}, {1e7, 3}};
  const auto c = gohome::centerline_from_bounds(left, right);
  EXPECT_EQ(c.centerline.size(), 2u);  // not 2e7 points
  EXPECT_NEAR(c.width, 3.0, 1e-9);
}

TEST(LaneGraph, PiecesContainingKnownPolygon) {
  // Lanelet 1: x 0..20 along y=0, width 4 -> two rectangles [0,10]x[-2,2] and [10,20]x[-2,2].
  // Lanelet 2: x 5..5 going north, y -10..10, width 2 -> one piece? 20 m -> 2 pieces:
  // [4,6]x[-10,0] and [4,6]x[0,10].
  std::vector<Lanelet> ls = {straight(1, {0, 0}, {20, 0}, 4.0), straight(2, {5, -10}, {5, 10}, 2.0)};
  const LaneGraph g = LaneGraph::build(ls, ModelConfig());
  ASSERT_EQ(g.pieces().size(), 4u);
  auto expected = [](double x, double y) {
    std::vector<int> e;
    if (x > 0 && x < 10 && std::abs(y) < 2) e.push_back(0);
    if (x > 10 && x < 20 && std::abs(y) < 2) e.push_back(1);
    if (std::abs(x - 5) < 1 && y > -10 && y < 0) e.push_back(2);
    if (std::abs(x - 5) < 1 && y > 0 && y < 10) e.push_back(3);
    return e;
  };
  EXPECT_EQ(g.pieces_containing(Vec2(5.5, 1.0)), (std::vector<int>{0, 3}));
  EXPECT_EQ(g.pieces_containing(Vec2(15, -1.9)), std::vector<int>{1});
  EXPECT_TRUE(g.pieces_containing(Vec2(-0.1, 0)).empty());
  EXPECT_TRUE(g.pieces_containing(Vec2(500, 500)).empty());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(-5, 25), uy(-12, 12);
  int hits = 0;
  for (int i = 0; i < 5000; ++i) {
    const double x = ux(rng), y = uy(rng);
    // Stay clear of the edges, where a half-open rule could go either way.
    const double edge = std::min({std::abs(x), std::abs(x - 10), std::abs(x - 20), std::abs(std::abs(y) - 2),
                                  std::abs(std::abs(x - 5) - 1), std::abs(y), std::abs(std::abs(y) - 10)});
    if (edge < 1e-6) continue;
    const auto e = expected(x, y);
    hits += !e.empty();
    ASSERT_EQ(g.pieces_containing(Vec2(x, y)), e) << x << ", " << y;
  }
  EXPECT_GT(hits, 500);
}

TEST(LaneGraph, NearestLaneAndNearQueriesMatchBruteForce) {
  // A scattered map of short lanes, including one far away to stretch the grid.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-300, 300), ang(-M_PI, M_PI), len(3, 40);
  std::vector<Lanelet> ls;
  for (int i = 0; i < 120; ++i) {
    const Vec2 a(u(rng), u(rng));
    const double t = ang(rng);
    ls.push_back(straight(i, a, a + len(rng) * Vec2(std::cos(t), std::sin(t)), 3.0));
  }
  ls.push_back(straight(1000, {5000, 5000}, {5010, 5000}, 3.0));
  const LaneGraph g = LaneGraph::build(ls, ModelConfig());
  ASSERT_TRUE(g.warnings().empty());
  std::vector<int> near;
  for (int i = 0; i < 400; ++i) {
    const Vec2 q = i % 50 == 0 ? Vec2(u(rng) * 30, u(rng) * 30) : Vec2(u(rng) * 1.2, u(rng) * 1.2);
    double brute = std::numeric_limits<double>::infinity();
    for (const auto& p : g.pieces())
      for (int k = 0; k < p.points.rows(); ++k) brute = std::min(brute, (p.points.row(k).transpose() - q).norm());
    ASSERT_NEAR(g.distance_to_nearest_lane(q), brute, 1e-9) << q.transpose();

    const double half = 64.0;
    g.pieces_near(q, half, near);
    std::vector<int> sorted = near;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_TRUE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) << "duplicates";
    for (size_t pi = 0; pi < g.pieces().size(); ++pi) {
      const auto& p = g.pieces()[pi];
      bool inside = false;
      for (int k = 0; k < p.points.rows(); ++k)
        inside = inside || (std::abs(p.points(k, 0) - q.x()) <= half && std::abs(p.points(k, 1) - q.y()) <= half);
      if (inside) ASSERT_TRUE(std::binary_search(sorted.begin(), sorted.end(), static_cast<int>(pi))) << pi;
    }
  }
  EXPECT_EQ(LaneGraph().distance_to_nearest_lane(Vec2(0, 0)), std::numeric_limits<double>::infinity());
}

namespace {

// A straight lanelet along +x from x0 to x1 between the bounds y = left and y = right (left > right).
Lanelet bounded(int64_t id, double x0, double x1, double left, double right) {
  Lanelet l;
  l.id = id;
  l.left_bound = {{x0, left}, {x1, left}};
  l.right_bound = {{x0, right}, {x1, right}};
  return l;
}

// The pieces of one source lanelet's sub-lane, in piece order.
std::vector<int> pieces_of(const LaneGraph& g, int64_t lanelet, int sub) {
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(g.pieces().size()); ++i)
    if (g.pieces()[i].lanelet_id == lanelet && g.pieces()[i].sub_lane == sub) out.push_back(i);
  return out;
}

bool has(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }

}  // namespace

// A 12 m wide lanelet and lane_max_width 5: three sub-lanes 4 m wide, centred 4 m apart, each
// other's neighbours; its 4 m wide successor stays whole and follows all three; the 7 m wide one
// beside it splits in two, and its right sub-lane is the 12 m lanelet's left neighbour.
TEST(LaneGraph, WideLaneletsSplitIntoParallelSubLanes) {
  std::vector<Lanelet> ls;
  ls.push_back(bounded(10, 0, 20, 6, -6));    // 12 m wide
  ls.push_back(bounded(11, 20, 40, 2, -2));   // 4 m, its successor
  ls.push_back(bounded(12, 0, 20, 13, 6));    // 7 m, to its left
  ls[0].successors = {11};
  ls[1].predecessors = {10};
  ls[0].left_neighbors = {12};
  ls[2].right_neighbors = {10};
  ModelConfig cfg;
  cfg.lane_split_length = 20.0;  // one piece per lanelet
  const LaneGraph whole = LaneGraph::build(ls, cfg);
  ASSERT_EQ(whole.pieces().size(), 3u);
  cfg.lane_max_width = 5.0;
  const LaneGraph g = LaneGraph::build(ls, cfg);
  ASSERT_EQ(g.pieces().size(), 6u) << "3 + 1 + 2 pieces";
  EXPECT_TRUE(g.warnings().empty());
  for (int k = 0; k < 3; ++k) {
    const std::vector<int> p = pieces_of(g, 10, k);
    ASSERT_EQ(p.size(), 1u) << "sub-lane " << k;
    const auto& piece = g.pieces()[p[0]];
    EXPECT_EQ(piece.num_sub_lanes, 3);
    for (int i = 0; i < piece.points.rows(); ++i) {
      EXPECT_NEAR(piece.points(i, 1), 4.0 - 4.0 * k, 1e-9);  // left bound first
      EXPECT_NEAR(piece.widths[i], 4.0, 1e-9);
    }
    // Neighbours across, the successor along.
    const auto& rel = piece.relations;
    EXPECT_EQ(k > 0, k > 0 && has(rel[gohome::kLeft], pieces_of(g, 10, k - 1)[0]));
    EXPECT_EQ(k < 2, k < 2 && has(rel[gohome::kRight], pieces_of(g, 10, k + 1)[0]));
    EXPECT_TRUE(has(rel[gohome::kSucc], pieces_of(g, 11, 0)[0]));
  }
  const auto& succ = g.pieces()[pieces_of(g, 11, 0)[0]];
  EXPECT_EQ(succ.num_sub_lanes, 1);
  EXPECT_EQ(succ.relations[gohome::kPred].size(), 3u) << "the whole successor follows every sub-lane";
  EXPECT_EQ(pieces_of(g, 12, 0).size() + pieces_of(g, 12, 1).size(), 2u);
  EXPECT_TRUE(has(g.pieces()[pieces_of(g, 10, 0)[0]].relations[gohome::kLeft], pieces_of(g, 12, 1)[0]))
      << "the leftmost sub-lane's left neighbour is the nearer half of the lanelet to its left";
  // Every point across the 12 m lanelet is within 2 m (a raster's half width) of a sub-lane's
  // centreline; kept whole, its edges were 6 m from the only one.
  for (double y = -6; y <= 6; y += 0.25) {
    double nearest = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) nearest = std::min(nearest, std::abs(y - g.pieces()[pieces_of(g, 10, k)[0]].points(0, 1)));
    EXPECT_LE(nearest, 2.0 + 1e-9) << "y = " << y;
  }
  EXPECT_NEAR(whole.pieces()[pieces_of(whole, 10, 0)[0]].points(0, 1), 0.0, 1e-9);
}

// Off (0) and too narrow lanelets leave the map as it was, a lanelet wide only where it flares
// too (the median width counts); a lanelet without bounds (a width attribute only) is never
// split; a sliver width is refused by the config.
TEST(LaneGraph, LaneSplitOnlyWhereBoundsAreWide) {
  std::vector<Lanelet> ls{bounded(1, 0, 20, 2, -2), straight(2, {0, 10}, {20, 10}, 12.0)};
  Lanelet flare = bounded(3, 0, 20, 22, 18);  // 4 m wide, 14 m over its last 2 m (a junction mouth)
  flare.left_bound = {{0, 22}, {18, 22}, {20, 27}};
  flare.right_bound = {{0, 18}, {18, 18}, {20, 13}};
  ls.push_back(flare);
  ModelConfig cfg;
  cfg.lane_max_width = 5.0;
  const LaneGraph g = LaneGraph::build(ls, cfg);
  for (const auto& p : g.pieces()) EXPECT_EQ(p.num_sub_lanes, 1);
  EXPECT_EQ(g.pieces().size(), LaneGraph::build(ls, ModelConfig()).pieces().size());
  cfg.lane_max_width = 0.5;
  EXPECT_THROW(cfg.validate(), gohome::ConfigError);
  cfg.lane_max_width = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(cfg.validate(), gohome::ConfigError);
}
