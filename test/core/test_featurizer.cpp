#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <string>

#include "gohome/errors.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/lane_graph.hpp"

#include "allocation_counter.hpp"
#include "scene_helpers.hpp"

using gohome::Agent;
using gohome::AgentState;
using gohome::Features;
using gohome::Featurizer;
using gohome::Lanelet;
using gohome::LaneGraph;
using gohome::ModelConfig;
using gohome::RasterCells;
using gohome::Vec2;

namespace {

using Pairs = std::vector<std::pair<int, int>>;

using gohome_test::straight;

// An agent moving with constant world velocity (vx, vy) and yaw, sampled every dt on [t0, t1].
Agent track(int64_t id, Vec2 p0, Vec2 v, double yaw, double t0, double t1, double dt) {
  Agent a;
  a.id = id;
  for (int k = 0; t0 + k * dt <= t1 + 1e-9; ++k) {
    AgentState s;
    s.t = t0 + k * dt;
    s.x = p0.x() + v.x() * s.t;
    s.y = p0.y() + v.y() * s.t;
    s.yaw = yaw;
    s.vx = v.x();
    s.vy = v.y();
    a.history.push_back(s);
  }
  return a;
}

}  // namespace

TEST(Featurizer, TargetHeadingNorthSeesLaneAheadAlongX) {
  ModelConfig cfg;
  // 40 m lanelet going north from the target at (100, 50).
  const LaneGraph g = LaneGraph::build({straight(1, {100, 50}, {100, 90}, 3.5)}, cfg);
  ASSERT_EQ(g.pieces().size(), 4u);
  // Target heading north at 5 m/s; another agent 10 m north of it and 2 m west, heading north too.
  std::vector<Agent> agents = {track(7, {100, 50 - 5 * 1.0}, {0, 5}, M_PI / 2, 0.0, 1.0, 0.1),
                               track(8, {98, 60 - 5 * 1.0}, {0, 5}, M_PI / 2, 0.0, 1.0, 0.1)};
  Featurizer fz(cfg);
  Features f;
  fz.featurize(g, agents, 0, 1.0, f);
  EXPECT_NEAR(f.frame.x, 100, 1e-9);
  EXPECT_NEAR(f.frame.y, 50, 1e-9);
  EXPECT_NEAR(f.frame.yaw, M_PI / 2, 1e-12);
  ASSERT_EQ(f.num_lanes, 4);
  for (int l = 0; l < 4; ++l) EXPECT_EQ(f.lane_piece[l], l);  // by distance: 0, 10, 20, 30 m
  const float s = 0.1f;
  for (int k = 0; k < cfg.lane_points; ++k) {
    const float* v = f.lane_points.row(0).data() + k * 5;
    EXPECT_NEAR(v[0], 10.0 * k / 9 * s, 1e-5);  // ahead
    EXPECT_NEAR(v[1], 0.0, 1e-5);
    EXPECT_NEAR(v[2], 1.0, 1e-6);  // tangent along +x
    EXPECT_NEAR(v[3], 0.0, 1e-6);
    EXPECT_NEAR(v[4], 3.5 * s, 1e-6);
  }
  // Second lane starts 10 m ahead.
  EXPECT_NEAR(f.lane_points(1, 0), 1.0, 1e-5);
  // Agents: target first, then the other one at (10, +2) in the target frame (west is left).
  ASSERT_EQ(f.num_agents, 2);
  EXPECT_EQ(f.agent_ids, (std::vector<int64_t>{7, 8}));
  const int last = (cfg.hist_steps - 1) * 6;
  EXPECT_NEAR(f.agent_feats(1, last + 0), 10 * s, 1e-5);
  EXPECT_NEAR(f.agent_feats(1, last + 1), 2 * s, 1e-5);
  EXPECT_NEAR(f.agent_feats(1, last + 2), 5 * s, 1e-6);  // speed
  EXPECT_NEAR(f.agent_feats(1, last + 3), 1.0, 1e-6);    // same heading: yaw_rel 0
  EXPECT_NEAR(f.agent_feats(1, last + 4), 0.0, 1e-6);
  EXPECT_EQ(f.agent_feats(1, last + 5), 1.0f);
  // Target history: at step k it was (9-k)*0.1 s ago, 5 m/s behind along -x.
  for (int k = 0; k < cfg.hist_steps; ++k) {
    EXPECT_NEAR(f.target_hist[k * 3 + 0], -5.0 * (9 - k) * 0.1 * s, 1e-5) << k;
    EXPECT_NEAR(f.target_hist[k * 3 + 1], 0.0, 1e-5);
    EXPECT_EQ(f.target_hist[k * 3 + 2], 1.0f);
  }
}

TEST(Featurizer, SplitIntoRoundedPiecesWithChainIntact) {
  ModelConfig cfg;  // lane_split_length 10
  // 35 m: round(3.5) = 4 pieces (std::lround rounds halves away from zero), 8.75 m each;
  // then a 14 m successor: round(1.4) = 1 piece; a 16 m one: round(1.6) = 2.
  Lanelet a = straight(1, {0, 0}, {35, 0}, 3.5);
  Lanelet b = straight(2, {35, 0}, {49, 0}, 3.5);
  Lanelet c = straight(3, {49, 0}, {65, 0}, 3.5);
  a.successors = {2};
  b.predecessors = {1};
  b.successors = {3};
  c.predecessors = {2};
  const LaneGraph g = LaneGraph::build({a, b, c}, cfg);
  ASSERT_EQ(g.pieces().size(), 7u);
  for (int j = 0; j < 4; ++j) {
    const auto& p = g.pieces()[j];
    EXPECT_EQ(p.lanelet_id, 1);
    EXPECT_EQ(p.piece_index, j);
    EXPECT_EQ(p.num_pieces, 4);
    EXPECT_NEAR(p.length, 8.75, 1e-9);
    EXPECT_NEAR(p.points(0, 0), 8.75 * j, 1e-9);
    EXPECT_NEAR(p.points(cfg.lane_points - 1, 0), 8.75 * (j + 1), 1e-9);
  }
  using V = std::vector<int>;
  const auto& P = g.pieces();
  EXPECT_EQ(P[0].relations[gohome::kPred], V{});
  EXPECT_EQ(P[0].relations[gohome::kSucc], V{1});
  EXPECT_EQ(P[1].relations[gohome::kPred], V{0});
  EXPECT_EQ(P[1].relations[gohome::kSucc], V{2});
  EXPECT_EQ(P[3].relations[gohome::kSucc], V{4});  // into lanelet 2
  EXPECT_EQ(P[4].relations[gohome::kPred], V{3});
  EXPECT_EQ(P[4].num_pieces, 1);
  EXPECT_NEAR(P[4].length, 14.0, 1e-9);
  EXPECT_EQ(P[4].relations[gohome::kSucc], V{5});
  EXPECT_EQ(P[5].relations[gohome::kPred], V{4});
  EXPECT_EQ(P[5].num_pieces, 2);
  EXPECT_EQ(P[6].relations[gohome::kSucc], V{});
  // The raster of the last piece of lanelet 1 (x 26.25..35) continues into lanelet 2: a cell
  // 20 m along it is at x = 26.25 + 19.75 = 46, past lanelet 1's end.
  const int cols = cfg.raster_cols();
  EXPECT_NEAR(P[3].cell_xy((cfg.raster_rows() - 1) * cols, 0), 26.25 + 19.75, 1e-9);
  // The last piece (x 57..65) has no successor: its raster goes on straight past x = 65.
  const int far = (cfg.raster_rows() - 1) * cols;
  EXPECT_NEAR(P[6].cell_xy(far, 0), 57 + 19.75, 1e-9);
  EXPECT_NEAR(P[6].cell_xy(far, 1), -1.75, 1e-9);
  EXPECT_NEAR(P[6].cell_heading[far], 0.0, 1e-12);
  EXPECT_EQ(P[6].cell_occupancy[far], 0.0f);
  EXPECT_EQ(P[6].cell_occupancy[cols + 1], 1.0f);  // row 1, inside the lane
}

TEST(Featurizer, RelationsOnHandMadeGraph) {
  ModelConfig cfg;
  // A: y=0, x 0..20 (2 pieces); B: y=3.5 (left of A), x 0..30 (3 pieces); C: successor of A,
  // x 20..30 (1 piece). Pieces: A0=0 A1=1 B0=2 B1=3 B2=4 C0=5.
  Lanelet A = straight(10, {0, 0}, {20, 0}, 3.5);
  Lanelet B = straight(20, {0, 3.5}, {30, 3.5}, 3.5);
  Lanelet C = straight(30, {20, 0}, {30, 0}, 3.5);
  A.left_neighbors = {20};
  A.successors = {30};
  B.right_neighbors = {10};
  C.predecessors = {10};
  const LaneGraph g = LaneGraph::build({A, B, C}, cfg);
  ASSERT_EQ(g.pieces().size(), 6u);
  using V = std::vector<int>;
  // Neighbours by overlapping normalised arc length: A0 [0,1/2] meets B0 [0,1/3] and B1 [1/3,2/3].
  EXPECT_EQ(g.pieces()[0].relations[gohome::kLeft], (V{2, 3}));
  EXPECT_EQ(g.pieces()[1].relations[gohome::kLeft], (V{3, 4}));
  EXPECT_EQ(g.pieces()[3].relations[gohome::kRight], (V{0, 1}));
  EXPECT_EQ(g.pieces()[2].relations[gohome::kRight], (V{0}));

  // Target at the start of A heading +x. Distances of closest points: A0 0, B0 3.5, A1 10,
  // B1 sqrt(10^2+3.5^2), C0 20, B2 sqrt(20^2+3.5^2) -> slots A0=0 B0=1 A1=2 B1=3 C0=4 B2=5.
  std::vector<Agent> agents = {track(1, {0, 0}, {0, 0}, 0.0, 0.0, 1.0, 0.1)};
  Featurizer fz(cfg);
  Features f;
  fz.featurize(g, agents, 0, 1.0, f);
  ASSERT_EQ(f.num_lanes, 6);
  EXPECT_EQ(f.lane_piece, (V{0, 2, 1, 3, 5, 4}));
  EXPECT_EQ(f.relations[gohome::kPred], (Pairs{{2, 0}, {3, 1}, {4, 2}, {5, 3}}));
  EXPECT_EQ(f.relations[gohome::kSucc], (Pairs{{0, 2}, {1, 3}, {2, 4}, {3, 5}}));
  EXPECT_EQ(f.relations[gohome::kLeft], (Pairs{{0, 1}, {0, 3}, {2, 3}, {2, 5}}));
  EXPECT_EQ(f.relations[gohome::kRight], (Pairs{{1, 0}, {3, 0}, {3, 2}, {5, 2}}));

  // Capped to 3 lanes (A0, B0, A1): only relations among kept lanes remain.
  ModelConfig small = cfg;
  small.max_lanes = 3;
  Featurizer fz3(small);
  Features f3;
  fz3.featurize(g, agents, 0, 1.0, f3);
  ASSERT_EQ(f3.num_lanes, 3);
  EXPECT_EQ(f3.lane_piece, (V{0, 2, 1}));
  EXPECT_EQ(f3.relations[gohome::kPred], (Pairs{{2, 0}}));
  EXPECT_EQ(f3.relations[gohome::kSucc], (Pairs{{0, 2}}));
  EXPECT_EQ(f3.relations[gohome::kLeft], (Pairs{{0, 1}}));
  EXPECT_EQ(f3.relations[gohome::kRight], (Pairs{{1, 0}}));

  // The same Features reused across configs and graphs: nothing of the previous call leaks in
  // (featurize keeps a piece -> lane table between calls, all -1 when it returns).
  fz3.featurize(g, agents, 0, 1.0, f);
  EXPECT_EQ(f.relations, f3.relations);
  const LaneGraph g2 = LaneGraph::build({A, C}, cfg);  // 3 pieces: A0 A1 C0
  fz.featurize(g2, agents, 0, 1.0, f);
  ASSERT_EQ(f.lane_piece, (V{0, 1, 2}));
  EXPECT_EQ(f.relations[gohome::kSucc], (Pairs{{0, 1}, {1, 2}}));
  EXPECT_TRUE(f.relations[gohome::kLeft].empty());
  fz.featurize(g, agents, 0, 1.0, f);
  EXPECT_EQ(f.relations[gohome::kLeft], (Pairs{{0, 1}, {0, 3}, {2, 3}, {2, 5}}));
  EXPECT_EQ(f.relations[gohome::kPred], (Pairs{{2, 0}, {3, 1}, {4, 2}, {5, 3}}));
}

TEST(Featurizer, HistoryInterpolationAndInvalidSteps) {
  ModelConfig cfg;  // dt 0.1, 10 steps
  Agent t;
  t.id = 5;
  // x = 10 t (10 m/s along +x), sampled irregularly, one invalid sample, one 0.4 s gap.
  auto add = [&t](double time, bool valid) {
    AgentState s;
    s.t = time;
    s.x = valid ? 10 * time : 999.0;
    s.vx = 10;
    s.valid = valid;
    t.history.push_back(s);
  };
  add(0.0, true);
  add(0.1, true);
  add(0.2, false);
  add(0.3, true);
  add(0.7, true);
  add(0.75, true);
  add(0.9004, true);  // within 1 ms of t_now = 0.9: taken as is
  const LaneGraph g = LaneGraph::build({straight(1, {0, 0}, {40, 0}, 3.5)}, cfg);
  Featurizer fz(cfg);
  Features f;
  fz.featurize(g, {t}, 0, 0.9, f);
  EXPECT_NEAR(f.frame.x, 9.004, 1e-12);
  // Step k is at t = 0.1 k. Expected world x, or NaN for an invalid step:
  // 0.2 between 0.1 and 0.3 (0.2 apart: allowed) -> 2; 0.4..0.6 lie in a 0.4 s gap -> invalid;
  // 0.8 between 0.75 and 0.9004 -> 8; 0.9 -> the sample itself, 9.004.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double expected_x[10] = {0, 1, 2, 3, nan, nan, nan, 7, 8, 9.004};
  for (int k = 0; k < 10; ++k) {
    SCOPED_TRACE(k);
    const float* v = f.agent_feats.row(0).data() + k * 6;
    if (std::isnan(expected_x[k])) {
      for (int c = 0; c < 6; ++c) EXPECT_EQ(v[c], 0.0f);
      EXPECT_EQ(f.target_hist[k * 3 + 2], 0.0f);
    } else {
      EXPECT_NEAR(v[0], (expected_x[k] - 9.004) * 0.1, 1e-5);
      EXPECT_NEAR(v[2], 1.0, 1e-6);  // 10 m/s * 0.1
      EXPECT_EQ(v[5], 1.0f);
      EXPECT_NEAR(f.target_hist[k * 3 + 0], (expected_x[k] - 9.004) * 0.1, 1e-5);
      EXPECT_EQ(f.target_hist[k * 3 + 2], 1.0f);
    }
  }

  // Yaw is interpolated on the shorter arc (through pi, not through 0).
  Agent turn;
  AgentState a, b;
  a.t = 0.0;
  a.yaw = 3.0;
  b.t = 0.2;
  b.yaw = -3.0;
  turn.history = {a, b};
  AgentState mid;
  ASSERT_TRUE(fz.state_at(turn, 0.1, mid));
  EXPECT_NEAR(std::cos(mid.yaw), -1.0, 1e-9);
  EXPECT_NEAR(std::abs(std::sin(mid.yaw)), 0.0, 1e-9);
  EXPECT_FALSE(fz.state_at(turn, 0.3, mid));   // after the last sample
  EXPECT_FALSE(fz.state_at(turn, -0.1, mid));  // before the first
}

TEST(Featurizer, KeepRecentTargetStatesEqualsAYoungerTrack) {
  ModelConfig cfg;  // dt 0.1, 10 steps
  const LaneGraph g = LaneGraph::build({straight(1, {-50, 0}, {50, 0}, 3.5), straight(2, {-50, 4}, {50, 4}, 3.5)}, cfg);
  const double t_now = 2.0;
  const std::vector<Agent> full = {track(7, {-20, 0}, {8, 0.5}, 0.06, 0.0, t_now, 0.1),
                                   track(8, {-25, 4}, {9, 0}, 0.0, 0.0, t_now, 0.1),
                                   track(9, {-10, 0}, {5, 0}, 0.0, 0.0, t_now, 0.1)};
  Featurizer fz(cfg);
  for (int keep = 1; keep <= cfg.hist_steps; ++keep) {
    SCOPED_TRACE(keep);
    Features cut, young;
    fz.featurize(g, full, 0, t_now, cut);
    fz.keep_recent_target_states(keep, cut);
    // The same scene with the target's track begun keep - 1 steps before t_now.
    std::vector<Agent> agents = full;
    auto& h = agents[0].history;
    h.erase(h.begin(), h.end() - keep);
    fz.featurize(g, agents, 0, t_now, young);
    ASSERT_EQ(cut.num_agents, young.num_agents);
    EXPECT_EQ(cut.agent_ids, young.agent_ids);
    EXPECT_EQ(cut.agent_feats, young.agent_feats);
    EXPECT_EQ(cut.target_hist, young.target_hist);
    EXPECT_EQ(cut.lane_points, young.lane_points);
    // And it did clear something (the other agents keep their whole histories).
    EXPECT_EQ(young.target_hist[(cfg.hist_steps - keep) * 3 + 2], 1.0f);
    if (keep < cfg.hist_steps) EXPECT_EQ(young.target_hist[(cfg.hist_steps - keep - 1) * 3 + 2], 0.0f);
    EXPECT_EQ(young.agent_feats(1, 5), 1.0f);
  }
  Features f;
  fz.featurize(g, full, 0, t_now, f);
  EXPECT_THROW(fz.keep_recent_target_states(0, f), gohome::InputError);
  EXPECT_THROW(fz.keep_recent_target_states(cfg.hist_steps + 1, f), gohome::InputError);
}

TEST(Featurizer, AgentAndLaneCaps) {
  ModelConfig cfg;
  cfg.max_agents = 4;
  cfg.max_lanes = 3;
  // Ten parallel lanes at y = 0, 4, 8, ... and a target at the origin heading +x.
  std::vector<Lanelet> ls;
  for (int i = 0; i < 10; ++i) ls.push_back(straight(100 + i, {-5, 4.0 * i}, {5, 4.0 * i}, 3.5));
  const LaneGraph g = LaneGraph::build(ls, cfg);
  std::vector<Agent> agents;
  // Others at x = 30, 6, 24, 12, 18 (ids 1..5), one outside the square (x=70 > 64), one with no
  // state at t_now, one with NaN position, all placed nearer than the kept ones where possible.
  const double xs[5] = {30, 6, 24, 12, 18};
  for (int i = 0; i < 5; ++i) agents.push_back(track(1 + i, {xs[i], 0}, {0, 0}, 0, 0, 1, 0.1));
  agents.push_back(track(6, {70, 0}, {0, 0}, 0, 0, 1, 0.1));
  agents.push_back(track(7, {1, 0}, {0, 0}, 0, 0, 0.5, 0.1));
  Agent nan_agent = track(8, {2, 0}, {0, 0}, 0, 0, 1, 0.1);
  nan_agent.history.back().x = std::numeric_limits<double>::quiet_NaN();
  agents.push_back(nan_agent);
  agents.push_back(track(42, {0, 0}, {0, 0}, 0, 0, 1, 0.1));  // the target, last in the list
  Featurizer fz(cfg);
  Features f;
  fz.featurize(g, agents, agents.size() - 1, 1.0, f);
  EXPECT_EQ(f.agent_ids, (std::vector<int64_t>{42, 2, 4, 5}));  // target, then x = 6, 12, 18
  EXPECT_EQ(f.num_agents, 4);
  EXPECT_EQ(f.num_lanes, 3);
  EXPECT_EQ(f.lane_piece, (std::vector<int>{0, 1, 2}));  // y = 0, 4, 8

  // The 64 m half-side is inclusive, and a lane only partly inside counts.
  ModelConfig wide;
  const LaneGraph edge = LaneGraph::build({straight(1, {64, 20}, {74, 20}, 3.5),         // starts on the edge
                                           straight(2, {64.01, -20}, {74, -20}, 3.5)},  // just outside
                                          wide);
  Featurizer fzw(wide);
  fzw.featurize(edge, {track(9, {0, 0}, {0, 0}, 0, 0, 1, 0.1)}, 0, 1.0, f);
  EXPECT_EQ(f.lane_piece, std::vector<int>{0});
}

TEST(Featurizer, InputErrors) {
  ModelConfig cfg;
  const LaneGraph g = LaneGraph::build({straight(1, {0, 0}, {40, 0}, 3.5)}, cfg);
  Featurizer fz(cfg);
  Features f;
  // History ends 0.5 s before t_now.
  std::vector<Agent> stale = {track(3, {0, 0}, {1, 0}, 0, 0, 0.5, 0.1)};
  try {
    fz.featurize(g, stale, 0, 1.0, f);
    FAIL() << "no error";
  } catch (const gohome::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("agent 3"), std::string::npos) << e.what();
  }
  // Invalid at t_now, valid around it but 0.4 s apart: no interpolation either.
  std::vector<Agent> gap = {track(4, {0, 0}, {1, 0}, 0, 0, 2, 0.1)};
  gap[0].history.erase(gap[0].history.begin() + 9, gap[0].history.begin() + 12);  // t 0.9..1.1
  EXPECT_THROW(fz.featurize(g, gap, 0, 1.0, f), gohome::InputError);
  std::vector<Agent> invalid = {track(4, {0, 0}, {1, 0}, 0, 0, 2, 0.1)};
  invalid[0].history[10].valid = false;  // t = 1.0, but 0.9 and 1.1 are 0.2 apart: interpolated
  EXPECT_NO_THROW(fz.featurize(g, invalid, 0, 1.0, f));
  EXPECT_NEAR(f.frame.x, 1.0, 1e-9);
  EXPECT_THROW(fz.featurize(g, invalid, 1, 1.0, f), gohome::InputError);  // index out of range
  std::vector<Agent> nan_target = {track(6, {0, 0}, {1, 0}, 0, 0, 2, 0.1)};
  nan_target[0].history[10].yaw = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fz.featurize(g, nan_target, 0, 1.0, f), gohome::InputError);
}

TEST(Featurizer, NoAllocationAfterFirstCall) {
  ModelConfig cfg;
  std::vector<Lanelet> ls;
  for (int i = 0; i < 30; ++i) {
    Lanelet l = straight(i, {-50, 3.5 * i - 50}, {50, 3.5 * i - 50}, 3.5);
    if (i > 0) l.right_neighbors = {i - 1};
    if (i + 1 < 30) l.left_neighbors = {i + 1};
    ls.push_back(l);
  }
  const LaneGraph g = LaneGraph::build(ls, cfg);
  std::vector<Agent> agents;
  for (int i = 0; i < 40; ++i) agents.push_back(track(i, {-40.0 + 2 * i, 1.0 * (i % 7)}, {5, 0}, 0, 0, 2, 0.1));
  Featurizer fz(cfg);
  Features f;
  RasterCells cells;
  const int lanes[5] = {0, 1, 2, 3, 4};
  fz.featurize(g, agents, 3, 1.5, f);
  fz.raster_cells(g, f, lanes, 5, cells);
  const float* lp = f.lane_points.data();
  const float* geom = cells.geom.data();
  g_allocations = 0;
  g_counting = true;
  fz.featurize(g, agents, 17, 1.0, f);
  fz.raster_cells(g, f, lanes, 5, cells);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(f.lane_points.data(), lp);
  EXPECT_EQ(cells.geom.data(), geom);
  EXPECT_EQ(f.agent_ids[0], 17);
  EXPECT_GT(f.num_lanes, 5);
  EXPECT_FALSE(f.relations[gohome::kLeft].empty());
}

// piece_local_points: a function of the piece alone (the same under any rigid motion of the map),
// and what featurize() writes as lane_points for a target standing at the piece's first point
// with its first heading (the one code path for both).
TEST(Featurizer, PieceLocalPointsAreTheLanePointsOfATargetAtThePieceStart) {
  ModelConfig cfg;
  Lanelet bend;
  bend.id = 1;
  for (int k = 0; k <= 20; ++k) {  // a quarter circle of radius 30 m
    const double a = 0.5 * M_PI * k / 20.0;
    bend.centerline.emplace_back(30.0 * std::sin(a), 30.0 - 30.0 * std::cos(a));
  }
  bend.width = 3.5;
  const double yaw = 0.7, dx = 512.0, dy = -250.0;  // the rigid motion
  Lanelet moved = bend;
  for (auto& p : moved.centerline)
    p = Vec2(dx + std::cos(yaw) * p.x() - std::sin(yaw) * p.y(), dy + std::sin(yaw) * p.x() + std::cos(yaw) * p.y());
  const LaneGraph g = LaneGraph::build({bend}, cfg), gm = LaneGraph::build({moved}, cfg);
  ASSERT_EQ(g.pieces().size(), gm.pieces().size());
  ASSERT_GE(g.pieces().size(), 3u);
  Featurizer fz(cfg);
  const int n = cfg.lane_points * gohome::kLanePointDim;
  std::vector<float> a(n), b(n);
  for (int q = 0; q < static_cast<int>(g.pieces().size()); ++q) {
    fz.piece_local_points(g, q, a.data());
    fz.piece_local_points(gm, q, b.data());
    for (int i = 0; i < n; ++i) EXPECT_NEAR(a[i], b[i], 2e-6) << "piece " << q << " value " << i;
    EXPECT_NEAR(a[0], 0.0f, 1e-6);  // starts at the origin, heading along +x
    EXPECT_NEAR(a[1], 0.0f, 1e-6);
    EXPECT_NEAR(a[2], 1.0f, 1e-6);
    EXPECT_NEAR(a[3], 0.0f, 1e-6);
    const auto& piece = g.pieces()[q];
    // A target at the piece's first point with the piece's first heading, not moving.
    const double heading = std::atan2(piece.tangents(0, 1), piece.tangents(0, 0));
    std::vector<Agent> agents = {track(9, Vec2(piece.points(0, 0), piece.points(0, 1)), {0, 0}, heading, 0.0, 1.0, 0.1)};
    Features f;
    fz.featurize(g, agents, 0, 1.0, f);
    int slot = -1;
    for (int l = 0; l < f.num_lanes; ++l)
      if (f.lane_piece[l] == q) slot = l;
    ASSERT_GE(slot, 0) << "piece " << q << " not among the target's lanes";
    for (int i = 0; i < n; ++i) EXPECT_NEAR(f.lane_points(slot, i), a[i], 1e-6) << "piece " << q << " value " << i;
  }
  EXPECT_THROW(fz.piece_local_points(g, static_cast<int>(g.pieces().size()), a.data()), gohome::InputError);
  EXPECT_THROW(fz.piece_local_points(g, -1, a.data()), gohome::InputError);
}
