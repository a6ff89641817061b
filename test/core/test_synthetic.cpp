// Synthetic scenes, their writers and the UTM projection behind the OSM lat/lon.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>

#include "gohome/errors.hpp"
#include "gohome/sim/geo.hpp"
#include "gohome/sim/synthetic.hpp"

namespace gs = gohome::synthetic;
namespace geo = gohome::geo;
using gohome::Agent;
using gohome::AgentClass;
using gohome::Lanelet;
using gohome::Polyline;
using gohome::Scene;
using gohome::Vec2;
using gohome::kPi;

namespace {

double wrap(double a) { return std::remainder(a, 2 * kPi); }

double polyline_length(const Polyline& p) {
  double l = 0;
  for (size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

double point_segment_distance(const Vec2& q, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double f = len2 > 0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (q - (a + f * ab)).norm();
}

double distance_to_lanes(const Vec2& q, const std::vector<Lanelet>& lanelets) {
  double best = 1e300;
  for (const Lanelet& l : lanelets)
    for (size_t i = 1; i < l.centerline.size(); ++i)
      best = std::min(best, point_segment_distance(q, l.centerline[i - 1], l.centerline[i]));
  return best;
}

std::map<int64_t, const Lanelet*> by_id(const std::vector<Lanelet>& lanelets) {
  std::map<int64_t, const Lanelet*> m;
  for (const Lanelet& l : lanelets) m[l.id] = &l;
  return m;
}

std::string temp_dir() {
  char tmpl[] = "/tmp/gohome_synthetic_test_XXXXXX";
  const char* d = mkdtemp(tmpl);
  if (!d) throw std::runtime_error("mkdtemp failed");
  return d;
}

const std::vector<gs::Layout> kLayouts = {gs::Layout::StraightRoad,  gs::Layout::Curve,
                                          gs::Layout::Intersection4, gs::Layout::IntersectionT,
                                          gs::Layout::Merge,         gs::Layout::Roundabout};

Scene make(gs::Layout layout, uint64_t seed, double noise = 0.05, int agents = 12) {
  gs::Options opt;
  opt.layout = layout;
  opt.seed = seed;
  opt.num_agents = agents;
  opt.position_noise = noise;
  return gs::generate(opt);
}

// Every structural property the lane graph relies on.
void check_map(const std::vector<Lanelet>& lanelets, const std::string& name) {
  SCOPED_TRACE(name);
  ASSERT_FALSE(lanelets.empty());
  const auto ids = by_id(lanelets);
  ASSERT_EQ(ids.size(), lanelets.size()) << "duplicate ids";
  for (const Lanelet& l : lanelets) {
    SCOPED_TRACE("lanelet " + std::to_string(l.id));
    EXPECT_GT(l.id, 0);
    ASSERT_GE(l.centerline.size(), 2u);
    ASSERT_EQ(l.left_bound.size(), l.centerline.size());
    ASSERT_EQ(l.right_bound.size(), l.centerline.size());
    const double len = polyline_length(l.centerline);
    EXPECT_GE(len, 10.0 - 1e-6);
    EXPECT_LE(len, 40.0 + 1e-6);
    for (size_t i = 0; i < l.centerline.size(); ++i) {
      EXPECT_NEAR((l.left_bound[i] - l.right_bound[i]).norm(), 3.5, 1e-6);
      EXPECT_LT((0.5 * (l.left_bound[i] + l.right_bound[i]) - l.centerline[i]).norm(), 1e-6);
      if (i > 0) {
        const double step = (l.centerline[i] - l.centerline[i - 1]).norm();
        EXPECT_GT(step, 0.3);
        EXPECT_LT(step, 1.3);
      }
    }
    // The left bound lies to the left of the direction of travel.
    const Vec2 t = l.centerline[1] - l.centerline[0];
    const Vec2 d = l.left_bound[0] - l.centerline[0];
    EXPECT_GT(t.x() * d.y() - t.y() * d.x(), 0.0);
    // Bounds measured as polylines, not only point pairs, stay 3.5 m apart.
    for (size_t i = 0; i < l.left_bound.size(); i += 3) {
      double dmin = 1e300;
      for (size_t k = 1; k < l.right_bound.size(); ++k)
        dmin = std::min(dmin, point_segment_distance(l.left_bound[i], l.right_bound[k - 1], l.right_bound[k]));
      EXPECT_NEAR(dmin, 3.5, 0.05);
    }
    for (int64_t s : l.successors) {
      ASSERT_TRUE(ids.count(s)) << "unknown successor " << s;
      const Lanelet& b = *ids.at(s);
      EXPECT_TRUE(std::count(b.predecessors.begin(), b.predecessors.end(), l.id)) << "no back link from " << s;
      EXPECT_LT((l.centerline.back() - b.centerline.front()).norm(), 1e-6);
      EXPECT_LT((l.left_bound.back() - b.left_bound.front()).norm(), 1e-6);
      EXPECT_LT((l.right_bound.back() - b.right_bound.front()).norm(), 1e-6);
    }
    for (int64_t p : l.predecessors) {
      ASSERT_TRUE(ids.count(p));
      const auto& succ = ids.at(p)->successors;
      EXPECT_TRUE(std::count(succ.begin(), succ.end(), l.id));
    }
    for (int64_t n : l.left_neighbors) {
      ASSERT_TRUE(ids.count(n));
      const Lanelet& b = *ids.at(n);
      EXPECT_TRUE(std::count(b.right_neighbors.begin(), b.right_neighbors.end(), l.id));
      ASSERT_EQ(b.right_bound.size(), l.left_bound.size());
      for (size_t i = 0; i < l.left_bound.size(); ++i) EXPECT_LT((b.right_bound[i] - l.left_bound[i]).norm(), 1e-9);
      EXPECT_GT((b.centerline[1] - b.centerline[0]).dot(t), 0.0) << "neighbour drives the other way";
    }
    for (int64_t n : l.right_neighbors) {
      ASSERT_TRUE(ids.count(n));
      const auto& back = ids.at(n)->left_neighbors;
      EXPECT_TRUE(std::count(back.begin(), back.end(), l.id));
    }
  }
}

int count_if_lanelets(const std::vector<Lanelet>& ls, bool (*pred)(const Lanelet&)) {
  return static_cast<int>(std::count_if(ls.begin(), ls.end(), pred));
}

double heading_change(const Lanelet& l) {
  const size_t n = l.centerline.size();
  const Vec2 a = l.centerline[1] - l.centerline[0], b = l.centerline[n - 1] - l.centerline[n - 2];
  return wrap(std::atan2(b.y(), b.x()) - std::atan2(a.y(), a.x()));
}

}  // namespace

// ---- projection ----

TEST(Geo, UtmMatchesPyproj) {
  // Reference values: pyproj 3.7.2 (PROJ), "+proj=utm +zone=31 +datum=WGS84", printed to 1 um.
  struct Ref {
    double lat, lon, e, n;
  } refs[] = {{0.0, 0.0, 166021.443081, 0.0},
              {0.001, 0.002, 166244.300330, 110.682552},
              {-0.0005, -0.0007, 165943.442977, -55.341414},
              {0.02, -0.03, 162678.556141, 2213.716582},
              {48.0, 8.5, 910209.333304, 5330953.163952},
              {10.0, 3.0, 500000.000000, 1105412.491301}};
  for (const Ref& r : refs) {
    const Eigen::Vector2d en = geo::utm_forward({r.lat, r.lon}, 31, true);
    EXPECT_NEAR(en.x(), r.e, 1e-5) << r.lat << "," << r.lon;
    EXPECT_NEAR(en.y(), r.n, 1e-5) << r.lat << "," << r.lon;
  }
  EXPECT_EQ(geo::utm_zone(0.0), 31);
  EXPECT_EQ(geo::utm_zone(-0.001), 30);
  EXPECT_EQ(geo::utm_zone(8.5), 32);
  EXPECT_EQ(geo::utm_zone(-179.9), 1);
  EXPECT_EQ(geo::utm_zone(179.9), 60);
}

TEST(Geo, LocalProjectorAtOriginMatchesPyproj) {
  const geo::UtmLocalProjector proj({0.0, 0.0});
  EXPECT_EQ(proj.zone(), 31);
  EXPECT_TRUE(proj.north());
  // Reference: pyproj 3.7.2 inverse of zone 31N at (x + E0, y), E0 = 166021.44308054057.
  struct Ref {
    double x, y, lat, lon;
  } refs[] = {{100.0, 50.0, 0.0004517419255, 0.0008974351235},
              {-250.0, -80.0, -0.0007227849898, -0.0022435850326},
              {1500.0, 1200.0, 0.0108419313510, 0.0134615528316},
              {-3000.0, 2500.0, 0.0225865151041, -0.0269229444596}};
  for (const Ref& r : refs) {
    const geo::LatLon ll = proj.inverse(Vec2(r.x, r.y));
    EXPECT_NEAR(ll.lat, r.lat, 1e-12);  // 1e-12 deg ~ 0.1 mm
    EXPECT_NEAR(ll.lon, r.lon, 1e-12);
    const Vec2 back = proj.forward({r.lat, r.lon});
    EXPECT_NEAR(back.x(), r.x, 1e-4);
    EXPECT_NEAR(back.y(), r.y, 1e-4);
  }
  // INTERACTION fixture convention: a node 1 m east and 1 m north of the origin.
  const Vec2 one = proj.forward({0.00000903483, 0.00000897435});
  EXPECT_NEAR(one.x(), 1.0, 1e-3);
  EXPECT_NEAR(one.y(), 1.0, 1e-3);
}

TEST(Geo, RoundTrip) {
  const geo::UtmLocalProjector proj({0.0, 0.0});
  for (double x = -5000; x <= 5000; x += 625)
    for (double y = -5000; y <= 5000; y += 625) {
      const Vec2 back = proj.forward(proj.inverse(Vec2(x, y)));
      EXPECT_NEAR(back.x(), x, 1e-6);
      EXPECT_NEAR(back.y(), y, 1e-6);
    }
  // Far from the central meridian and at high latitude too.
  for (double lat : {-60.0, -10.0, 0.0, 35.0, 70.0})
    for (double lon : {-2.0, 0.0, 3.0, 7.5}) {
      const geo::LatLon ll = geo::utm_inverse(geo::utm_forward({lat, lon}, 31, lat >= 0), 31, lat >= 0);
      EXPECT_NEAR(ll.lat, lat, 1e-10);
      EXPECT_NEAR(ll.lon, lon, 1e-10);
    }
}

// ---- maps ----

TEST(SyntheticMap, LayoutNames) {
  for (gs::Layout l : kLayouts) EXPECT_EQ(gs::layout_from_string(gs::to_string(l)), l);
  EXPECT_THROW(gs::layout_from_string("spaghetti_junction"), gohome::InputError);
}

TEST(SyntheticMap, EveryLayoutIsConsistent) {
  for (gs::Layout l : kLayouts) check_map(make(l, 1, 0.05, 0).lanelets, gs::to_string(l));
}

TEST(SyntheticMap, StraightRoadHasThreeLanesEachWay) {
  const auto ls = make(gs::Layout::StraightRoad, 0, 0.05, 0).lanelets;
  // Middle lanes have both neighbours; each direction has one of them per piece.
  const int middle = count_if_lanelets(ls, [](const Lanelet& l) {
    return l.left_neighbors.size() == 1 && l.right_neighbors.size() == 1;
  });
  const int east = count_if_lanelets(ls, [](const Lanelet& l) { return l.centerline.back().x() > l.centerline.front().x(); });
  EXPECT_EQ(east * 2, static_cast<int>(ls.size()));
  EXPECT_EQ(middle * 3, static_cast<int>(ls.size()));
}

TEST(SyntheticMap, IntersectionMovements) {
  const auto ls = make(gs::Layout::Intersection4, 0, 0.05, 0).lanelets;
  int left = 0, right = 0, straight = 0, split = 0, joined = 0;
  for (const Lanelet& l : ls) {
    if (l.successors.size() == 2) ++split;
    if (l.predecessors.size() == 2) ++joined;
    const bool inside = l.centerline.front().norm() < 20 && l.centerline.back().norm() < 20 &&
                        !l.predecessors.empty() && !l.successors.empty() &&
                        polyline_length(l.centerline) < 30;
    if (!inside) continue;
    const double turn = heading_change(l);
    if (std::abs(turn) < 1e-6) ++straight;
    else if (std::abs(turn - kPi / 2) < 0.2) ++left;
    else if (std::abs(turn + kPi / 2) < 0.2) ++right;
  }
  EXPECT_EQ(straight, 8);  // 4 approaches x 2 lanes
  EXPECT_EQ(left, 4);
  EXPECT_EQ(right, 4);
  EXPECT_EQ(split, 8);   // each in-lane: straight + one turn
  EXPECT_EQ(joined, 8);  // each out-lane: straight + one turn
}

TEST(SyntheticMap, TIntersectionHasThreeArms) {
  const auto ls = make(gs::Layout::IntersectionT, 0, 0.05, 0).lanelets;
  for (const Lanelet& l : ls)
    for (const Vec2& p : l.centerline) EXPECT_LT(p.y(), 12.0 + 1e-9) << "nothing north of the junction";
  int turns = 0;
  for (const Lanelet& l : ls)
    if (std::abs(std::abs(heading_change(l)) - kPi / 2) < 0.2) ++turns;
  EXPECT_EQ(turns, 4);  // E->S left, W->S right, S->W left, S->E right
}

TEST(SyntheticMap, RoundaboutRingIsACycle) {
  const auto ls = make(gs::Layout::Roundabout, 0, 0.05, 0).lanelets;
  const auto ids = by_id(ls);
  // Start on a lanelet on the ring (radius 22 m) and follow the successor that stays on it.
  const Lanelet* start = nullptr;
  for (const Lanelet& l : ls)
    if (std::abs(l.centerline.front().norm() - 22) < 1e-6 && std::abs(l.centerline.back().norm() - 22) < 1e-6) start = &l;
  ASSERT_NE(start, nullptr);
  const Lanelet* cur = start;
  int ring = 0;
  double turned = 0;
  do {
    turned += heading_change(*cur) + 0;
    const Lanelet* next = nullptr;
    for (int64_t s : cur->successors)
      if (std::abs(ids.at(s)->centerline.back().norm() - 22) < 1e-6) next = ids.at(s);
    ASSERT_NE(next, nullptr);
    cur = next;
    ++ring;
  } while (cur != start && ring < 100);
  EXPECT_EQ(ring, 8);  // split at 4 entries and 4 exits
  int exits = 0, entries = 0;
  for (const Lanelet& l : ls) {
    if (l.successors.size() == 2) ++exits;
    if (l.predecessors.size() == 2) ++entries;
  }
  EXPECT_EQ(exits, 4);
  EXPECT_EQ(entries, 4);
}

TEST(SyntheticMap, MergeJoinsRampIntoRightLane) {
  const auto ls = make(gs::Layout::Merge, 0, 0.05, 0).lanelets;
  const auto ids = by_id(ls);
  int merges = 0;
  for (const Lanelet& l : ls)
    if (l.predecessors.size() == 2) {
      ++merges;
      EXPECT_FALSE(l.left_neighbors.empty());  // it is the right lane of the road
      EXPECT_TRUE(l.right_neighbors.empty());
    }
  EXPECT_EQ(merges, 1);
}

TEST(SyntheticMap, GridIsLargeEnoughForBenchmarks) {
  auto pieces = [](const std::vector<Lanelet>& ls) {
    int n = 0;
    for (const Lanelet& l : ls) n += std::max(1, static_cast<int>(std::lround(polyline_length(l.centerline) / 10.0)));
    return n;
  };
  const Scene small = gs::generate_grid(2, 1, 0, 0);
  check_map(small.lanelets, "grid 2x1");
  EXPECT_GE(pieces(small.lanelets), 140);
  const Scene big = gs::generate_grid(4, 4, 40, 0);
  check_map(big.lanelets, "grid 4x4");
  EXPECT_GT(pieces(big.lanelets), 1000);
  EXPECT_EQ(big.agents.size(), 40u);
  EXPECT_THROW(gs::generate_grid(0, 3, 1, 0), gohome::InputError);
}

// ---- agents ----

TEST(SyntheticAgents, StayOnLanesWithinSpeedLimits) {
  for (gs::Layout layout : kLayouts)
    for (uint64_t seed : {0, 1, 2}) {
      SCOPED_TRACE(std::string(gs::to_string(layout)) + " seed " + std::to_string(seed));
      const Scene sc = make(layout, seed);
      ASSERT_EQ(sc.agents.size(), 12u);
      for (const Agent& a : sc.agents) {
        EXPECT_EQ(a.cls, AgentClass::Vehicle);
        ASSERT_GE(a.history.size(), 2u);
        double max_dist = 0;
        for (size_t k = 0; k < a.history.size(); ++k) {
          const auto& st = a.history[k];
          EXPECT_TRUE(st.valid);
          EXPECT_GE(st.t, -1e-9);
          EXPECT_LE(st.t, 8.0 + 1e-9);
          max_dist = std::max(max_dist, distance_to_lanes(Vec2(st.x, st.y), sc.lanelets));
          const double v = std::hypot(st.vx, st.vy);
          EXPECT_GT(v, 0.5);
          EXPECT_LE(v, 15.0 + 1e-9);
          EXPECT_NEAR(wrap(std::atan2(st.vy, st.vx) - st.yaw), 0.0, 1e-9);
          if (k > 0) {
            const auto& pr = a.history[k - 1];
            EXPECT_NEAR(st.t - pr.t, 0.1, 1e-9);
            EXPECT_LE(std::abs(v - std::hypot(pr.vx, pr.vy)) / 0.1, 3.0 + 1e-6) << "agent " << a.id;
          }
        }
        EXPECT_LT(max_dist, 1.0) << "agent " << a.id;
      }
      EXPECT_NEAR(sc.current_time, 0.9, 1e-12);
    }
}

TEST(SyntheticAgents, KinematicsAreConsistent) {
  // Without noise, positions advance by the reported velocity, and curves are taken within the
  // lateral acceleration limit (2.5 m/s^2; yaw rate measured on the 1 m polyline, hence slack).
  int full = 0, partial = 0, slowed = 0;
  for (gs::Layout layout : kLayouts) {
    const Scene sc = make(layout, 5, 0.0);
    for (const Agent& a : sc.agents) {
      const auto& h = a.history;
      (h.front().t < 1e-9 && h.back().t > 8.0 - 1e-9 ? full : partial)++;
      double vmin = 1e9, vmax = 0;
      for (size_t k = 1; k + 1 < h.size(); ++k) {
        const Vec2 fd = (Vec2(h[k + 1].x, h[k + 1].y) - Vec2(h[k - 1].x, h[k - 1].y)) / 0.2;
        EXPECT_LT((fd - Vec2(h[k].vx, h[k].vy)).norm(), 0.3) << gs::to_string(layout) << " agent " << a.id;
        const double v = std::hypot(h[k].vx, h[k].vy);
        const double yaw_rate = wrap(h[k + 1].yaw - h[k - 1].yaw) / 0.2;
        EXPECT_LT(std::abs(v * yaw_rate), 2.9) << gs::to_string(layout) << " agent " << a.id;
        vmin = std::min(vmin, v);
        vmax = std::max(vmax, v);
      }
      if (vmax - vmin > 2.0) ++slowed;
    }
  }
  EXPECT_GT(full, 3 * partial / 2);  // most agents are there for the whole duration ...
  EXPECT_GT(partial, 0);         // ... some start late or leave early
  EXPECT_GT(slowed, 5);          // speed varies (curves, initial acceleration)
}

TEST(SyntheticAgents, NoOverlapAtStart) {
  for (gs::Layout layout : kLayouts)
    for (uint64_t seed : {0, 7}) {
      const Scene sc = make(layout, seed, 0.0, 20);
      std::vector<const Agent*> at0;
      for (const Agent& a : sc.agents)
        if (a.history.front().t < 1e-9) at0.push_back(&a);
      for (size_t i = 0; i < at0.size(); ++i)
        for (size_t j = 0; j < at0.size(); ++j) {
          if (i == j) continue;
          const auto &p = at0[i]->history.front(), &q = at0[j]->history.front();
          const Vec2 t(std::cos(p.yaw), std::sin(p.yaw));
          const Vec2 d(q.x - p.x, q.y - p.y);
          const bool same_lane = std::cos(q.yaw - p.yaw) > std::cos(kPi / 4) &&
                                 std::abs(t.x() * d.y() - t.y() * d.x()) < 1.5;
          if (same_lane) {
            EXPECT_GE(std::abs(d.dot(t)) - 0.5 * (at0[i]->length + at0[j]->length), 8.0 - 1e-6)
                << gs::to_string(layout) << " agents " << at0[i]->id << ", " << at0[j]->id;
          }
          EXPECT_GT(d.norm(), 2.5);
        }
    }
}

TEST(SyntheticAgents, DeterministicPerSeed) {
  for (gs::Layout layout : kLayouts) {
    const Scene a = make(layout, 3), b = make(layout, 3), c = make(layout, 4);
    ASSERT_EQ(a.agents.size(), b.agents.size());
    ASSERT_EQ(a.lanelets.size(), b.lanelets.size());
    bool differs = a.agents.size() != c.agents.size();
    for (size_t i = 0; i < a.agents.size(); ++i) {
      ASSERT_EQ(a.agents[i].history.size(), b.agents[i].history.size());
      EXPECT_EQ(a.agents[i].length, b.agents[i].length);
      for (size_t k = 0; k < a.agents[i].history.size(); ++k) {
        EXPECT_EQ(a.agents[i].history[k].x, b.agents[i].history[k].x);
        EXPECT_EQ(a.agents[i].history[k].y, b.agents[i].history[k].y);
        EXPECT_EQ(a.agents[i].history[k].vx, b.agents[i].history[k].vx);
      }
      if (!differs && i < c.agents.size())
        differs = c.agents[i].history.size() != a.agents[i].history.size() ||
                  c.agents[i].history[0].x != a.agents[i].history[0].x;
    }
    EXPECT_TRUE(differs) << gs::to_string(layout);
  }
}

TEST(SyntheticAgents, PedestriansWalkBesideTheRoad) {
  gs::Options opt;
  opt.layout = gs::Layout::Intersection4;
  opt.num_agents = 5;
  opt.num_pedestrians = 3;
  const Scene sc = gs::generate(opt);
  ASSERT_EQ(sc.agents.size(), 8u);
  int peds = 0;
  for (const Agent& a : sc.agents) {
    if (a.cls != AgentClass::Pedestrian) continue;
    ++peds;
    for (const auto& st : a.history) EXPECT_LE(std::hypot(st.vx, st.vy), 1.6 + 1e-9);
  }
  EXPECT_EQ(peds, 3);
}

TEST(SyntheticAgents, RejectsBadOptions) {
  gs::Options opt;
  opt.dt = 0;
  EXPECT_THROW(gs::generate(opt), gohome::InputError);
  opt = gs::Options{};
  opt.num_agents = -1;
  EXPECT_THROW(gs::generate(opt), gohome::InputError);
  opt = gs::Options{};
  opt.current_time = 9.0;
  EXPECT_THROW(gs::generate(opt), gohome::InputError);
}

// ---- writers ----

namespace {

// Just enough of the OSM XML this project writes (one element or child per line).
struct Osm {
  std::map<int64_t, std::pair<double, double>> nodes;  // id -> lat, lon
  std::map<int64_t, std::vector<int64_t>> ways;
  struct Rel {
    int64_t left = 0, right = 0;
    std::map<std::string, std::string> tags;
  };
  std::map<int64_t, Rel> relations;
  std::vector<int64_t> all_ids;
};

std::string attr(const std::string& line, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const size_t a = line.find(key);
  if (a == std::string::npos) return "";
  const size_t b = line.find('"', a + key.size());
  return line.substr(a + key.size(), b - a - key.size());
}

Osm parse_osm(const std::string& path) {
  Osm osm;
  std::ifstream in(path);
  std::string line;
  int64_t way = 0, rel = 0;
  while (std::getline(in, line)) {
    if (line.find("<node ") != std::string::npos) {
      const int64_t id = std::stoll(attr(line, "id"));
      osm.nodes[id] = {std::stod(attr(line, "lat")), std::stod(attr(line, "lon"))};
      osm.all_ids.push_back(id);
    } else if (line.find("<way ") != std::string::npos) {
      way = std::stoll(attr(line, "id"));
      osm.ways[way];
      osm.all_ids.push_back(way);
    } else if (line.find("<nd ") != std::string::npos) {
      osm.ways[way].push_back(std::stoll(attr(line, "ref")));
    } else if (line.find("</way>") != std::string::npos) {
      way = 0;
    } else if (line.find("<relation ") != std::string::npos) {
      rel = std::stoll(attr(line, "id"));
      osm.relations[rel];
      osm.all_ids.push_back(rel);
    } else if (line.find("<member ") != std::string::npos) {
      (attr(line, "role") == "left" ? osm.relations[rel].left : osm.relations[rel].right) =
          std::stoll(attr(line, "ref"));
    } else if (line.find("<tag ") != std::string::npos && rel != 0) {
      osm.relations[rel].tags[attr(line, "k")] = attr(line, "v");
    } else if (line.find("</relation>") != std::string::npos) {
      rel = 0;
    }
  }
  return osm;
}

}  // namespace

TEST(SyntheticWriters, Lanelet2OsmRoundTrip) {
  const std::string dir = temp_dir();
  const geo::UtmLocalProjector proj({0.0, 0.0});
  for (gs::Layout layout : {gs::Layout::Intersection4, gs::Layout::Roundabout, gs::Layout::StraightRoad, gs::Layout::Merge}) {
    SCOPED_TRACE(gs::to_string(layout));
    const auto ls = make(layout, 0, 0.05, 0).lanelets;
    const std::string path = dir + "/" + gs::to_string(layout) + ".osm";
    gs::write_lanelet2_osm(path, ls);
    const Osm osm = parse_osm(path);
    std::set<int64_t> unique(osm.all_ids.begin(), osm.all_ids.end());
    EXPECT_EQ(unique.size(), osm.all_ids.size()) << "ids must be unique across nodes, ways and relations";
    ASSERT_EQ(osm.relations.size(), ls.size());
    auto xy = [&](int64_t node) {
      const auto& ll = osm.nodes.at(node);
      return proj.forward({ll.first, ll.second});
    };
    for (const Lanelet& l : ls) {
      ASSERT_TRUE(osm.relations.count(l.id));
      const Osm::Rel& r = osm.relations.at(l.id);
      EXPECT_EQ(r.tags.at("type"), "lanelet");
      EXPECT_EQ(r.tags.at("subtype"), "road");
      for (int side = 0; side < 2; ++side) {
        const Polyline& bound = side == 0 ? l.left_bound : l.right_bound;
        const auto& nodes = osm.ways.at(side == 0 ? r.left : r.right);
        ASSERT_EQ(nodes.size(), bound.size());
        for (size_t i = 0; i < bound.size(); ++i) EXPECT_LT((xy(nodes[i]) - bound[i]).norm(), 0.01);
      }
    }
    // lanelet2 connectivity: successors share the joint's nodes, neighbours share a way.
    const auto ids = by_id(ls);
    for (const Lanelet& l : ls) {
      const Osm::Rel& a = osm.relations.at(l.id);
      for (int64_t s : l.successors) {
        const Osm::Rel& b = osm.relations.at(s);
        EXPECT_EQ(osm.ways.at(a.left).back(), osm.ways.at(b.left).front());
        EXPECT_EQ(osm.ways.at(a.right).back(), osm.ways.at(b.right).front());
      }
      for (int64_t n : l.left_neighbors) EXPECT_EQ(a.left, osm.relations.at(n).right);
    }
  }
}

TEST(SyntheticWriters, Lanelet2OsmRejectsBadLanelets) {
  const std::string dir = temp_dir();
  std::vector<Lanelet> ls(2);
  ls[0].id = ls[1].id = 5;
  for (Lanelet& l : ls) l.centerline = {Vec2(0, 0), Vec2(10, 0)}, l.width = 3.0;
  EXPECT_THROW(gs::write_lanelet2_osm(dir + "/dup.osm", ls), gohome::InputError);
  ls[1].id = 6;
  gs::write_lanelet2_osm(dir + "/ok.osm", ls);  // bounds derived from centerline and width
  const Osm osm = parse_osm(dir + "/ok.osm");
  EXPECT_EQ(osm.relations.size(), 2u);
  const geo::UtmLocalProjector proj({0.0, 0.0});
  const auto& left = osm.ways.at(osm.relations.at(5).left);
  const auto& ll = osm.nodes.at(left.front());
  EXPECT_LT((proj.forward({ll.first, ll.second}) - Vec2(0, 1.5)).norm(), 0.01);
  ls[1].width = std::nan("");
  EXPECT_THROW(gs::write_lanelet2_osm(dir + "/bad.osm", ls), gohome::InputError);
}

TEST(SyntheticWriters, InteractionCsv) {
  const std::string dir = temp_dir();
  gs::Options opt;
  opt.num_agents = 6;
  opt.num_pedestrians = 1;
  Scene sc = gs::generate(opt);
  sc.agents[0].history[3].valid = false;
  std::reverse(sc.agents.begin(), sc.agents.end());  // the writer sorts by track
  size_t expected = 0;
  for (const Agent& a : sc.agents)
    for (const auto& st : a.history) expected += st.valid;
  const std::string path = dir + "/tracks.csv";
  gs::write_interaction_csv(path, sc.agents);
  std::ifstream in(path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width");
  size_t rows = 0;
  long long prev_track = -1, prev_frame = 0;
  std::set<std::string> types;
  while (std::getline(in, line)) {
    ++rows;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    ASSERT_EQ(f.size(), 11u) << line;
    const long long track = std::stoll(f[0]), frame = std::stoll(f[1]), ts = std::stoll(f[2]);
    EXPECT_EQ(ts, frame * 100);
    EXPECT_GE(frame, 1);
    if (track == prev_track) {
      EXPECT_GT(frame, prev_frame);
    } else {
      EXPECT_GT(track, prev_track);
    }
    prev_track = track;
    prev_frame = frame;
    types.insert(f[3]);
    const Agent& a = *std::find_if(sc.agents.begin(), sc.agents.end(), [&](const Agent& x) { return x.id == track; });
    const auto& st = *std::find_if(a.history.begin(), a.history.end(),
                                   [&](const gohome::AgentState& s) { return std::lround(s.t * 10) + 1 == frame; });
    EXPECT_NEAR(std::stod(f[4]), st.x, 6e-4);
    EXPECT_NEAR(std::stod(f[8]), st.yaw, 6e-4);
  }
  EXPECT_EQ(rows, expected);
  EXPECT_EQ(types, (std::set<std::string>{"car", "pedestrian/bicycle"}));

  std::vector<Agent> off_grid(1);
  off_grid[0].history.resize(1);
  off_grid[0].history[0].t = 0.05;
  EXPECT_THROW(gs::write_interaction_csv(dir + "/bad.csv", off_grid), gohome::InputError);
}
