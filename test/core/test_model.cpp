// The full forward on a hand-built road of ~140 lane pieces and 10 agents: shapes, ranking,
// the raster/projection tail recomputed with scalar loops, heatmap support, determinism,
// completion, zero heap allocations on the second call, and the rank -> cells -> heatmap contract.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <map>
#include <new>
#include <set>

#include "gohome/errors.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/kernels/cell_head.hpp"
#include "gohome/kernels/gemm.hpp"
#include "gohome/lane_graph.hpp"
#include "gohome/model.hpp"

// ---- allocation counting: operator new and the C allocator both ---------------------------
// Not under AddressSanitizer, which owns the allocator (its build skips the allocation test).
#if defined(__SANITIZE_ADDRESS__)
#define GOHOME_COUNTS_ALLOCATIONS 0
#else
#define GOHOME_COUNTS_ALLOCATIONS 1
#endif
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
inline void note_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace

#if GOHOME_COUNTS_ALLOCATIONS
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void __libc_free(void*);
void* malloc(size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  note_allocation();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
}

void* operator new(size_t n) {
  note_allocation();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t) noexcept { __libc_free(p); }
#endif  // GOHOME_COUNTS_ALLOCATIONS

using namespace gohome;

namespace {

constexpr int kRoads = 12;          // parallel lanes, 3.5 m apart
constexpr int kSegments = 6;        // 20 m lanelets along x, from -60 to 60
constexpr double kLaneGap = 3.5;

int64_t lanelet_id(int road, int seg) { return 1000 * (road + 1) + seg; }

std::vector<Lanelet> road_lanelets() {
  std::vector<Lanelet> out;
  for (int r = 0; r < kRoads; ++r)
    for (int s = 0; s < kSegments; ++s) {
      Lanelet l;
      l.id = lanelet_id(r, s);
      const double y = (r - (kRoads - 1) / 2.0) * kLaneGap;
      const double x0 = -60.0 + 20.0 * s;
      for (int i = 0; i <= 10; ++i) l.centerline.push_back(Vec2(x0 + 2.0 * i, y + 0.02 * std::sin(x0 + 2.0 * i)));
      l.width = 3.5;
      if (s > 0) l.predecessors.push_back(lanelet_id(r, s - 1));
      if (s + 1 < kSegments) l.successors.push_back(lanelet_id(r, s + 1));
      if (r + 1 < kRoads) l.left_neighbors.push_back(lanelet_id(r + 1, s));
      if (r > 0) l.right_neighbors.push_back(lanelet_id(r - 1, s));
      out.push_back(l);
    }
  return out;
}

std::vector<Agent> road_agents(int n) {
  std::vector<Agent> out;
  for (int a = 0; a < n; ++a) {
    Agent ag;
    ag.id = 10 + a;
    const double y = ((a * 5) % kRoads - (kRoads - 1) / 2.0) * kLaneGap;
    const double speed = 6.0 + a;
    const double x_now = -20.0 + 7.0 * a;
    for (int k = 0; k < 12; ++k) {
      AgentState s;
      s.t = 0.1 * k;
      s.x = x_now - speed * (1.1 - s.t);
      s.y = y;
      s.vx = speed;
      ag.history.push_back(s);
    }
    out.push_back(ag);
  }
  return out;
}

struct Fixture {
  ModelConfig cfg;
  LaneGraph graph;
  std::vector<Agent> agents;
  std::unique_ptr<Featurizer> featurizer;
  std::unique_ptr<Model> model;
  explicit Fixture(unsigned seed = 3, ModelConfig config = ModelConfig{}) : cfg(std::move(config)) {
    graph = LaneGraph::build(road_lanelets(), cfg);
    agents = road_agents(10);
    featurizer = std::make_unique<Featurizer>(cfg);
    model = std::make_unique<Model>(WeightsFile::from_tensors(cfg, Model::random_tensors(cfg, seed)));
  }
  Features features(size_t target) const {
    Features f;
    featurizer->featurize(graph, agents, target, 1.1, f);
    return f;
  }
  // The Predictor's straight line: rank, the raster cells of the top-k, heatmap.
  void forward(const Features& f, Workspace& ws) const {
    model->rank(f, ws);
    featurizer->raster_cells(graph, f, ws.top_lanes.data(), static_cast<int>(ws.top_lanes.size()),
                             ws.cells);
    model->heatmap(ws.cells, ws);
  }
};

const Fixture& fixture() {
  static Fixture f;
  return f;
}

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace

TEST(Model, ShapesAndTopK) {
  const Fixture& fx = fixture();
  const ModelConfig& cfg = fx.cfg;
  Features f = fx.features(0);
  ASSERT_GE(f.num_lanes, 120);
  ASSERT_EQ(f.num_agents, 10);
  Workspace ws;
  fx.forward(f, ws);
  const int L = f.num_lanes, C = cfg.channels;
  EXPECT_GE(ws.lane_enc.rows(), L);
  EXPECT_EQ(ws.lane_enc.cols(), C);
  EXPECT_EQ(ws.agents.cols(), C);
  EXPECT_GE(ws.lane_scores.size(), L);
  const int k = std::min(cfg.top_k, L);
  ASSERT_EQ(static_cast<int>(ws.top_lanes.size()), k);
  EXPECT_EQ(ws.cells.num_lanes, k);
  EXPECT_GE(ws.cell_feats.rows(), k * cfg.raster_cells());
  EXPECT_EQ(ws.cell_feats.cols(), cfg.raster_channels);

  // Descending, ties to the lower index, and no lane outside the top-k beats the last one.
  std::set<int> chosen(ws.top_lanes.begin(), ws.top_lanes.end());
  EXPECT_EQ(static_cast<int>(chosen.size()), k);
  auto before = [&](int a, int b) {
    return ws.lane_scores[a] > ws.lane_scores[b] || (ws.lane_scores[a] == ws.lane_scores[b] && a < b);
  };
  for (int i = 1; i < k; ++i) EXPECT_TRUE(before(ws.top_lanes[i - 1], ws.top_lanes[i])) << i;
  for (int l = 0; l < L; ++l)
    if (!chosen.count(l)) EXPECT_TRUE(before(ws.top_lanes[k - 1], l)) << l;

  // Encodings are finite and post-ReLU where the spec has a ReLU.
  EXPECT_TRUE(ws.lane_enc.topRows(L).allFinite());
  EXPECT_GE(ws.graph2.topRows(L).minCoeff(), 0.0f);
  EXPECT_GE(ws.agents.topRows(f.num_agents).minCoeff(), 0.0f);
  for (int l = 0; l < L; ++l) {
    EXPECT_GT(ws.lane_scores[l], 0.0f);
    EXPECT_LT(ws.lane_scores[l], 1.0f);
  }
}

// Step 10 recomputed from ws.graph2 with scalar loops: Rf (k*h*w, Rc) of the top lanes.
std::vector<std::vector<double>> reference_raster_features(const ModelConfig& cfg, const WeightsFile& wf,
                                                           const Workspace& ws) {
  auto W = [&](const std::string& n) { return wf.at(n).data; };
  const int C = cfg.channels, Rc = cfg.raster_channels, h = cfg.raster_rows(), w = cfg.raster_cols();
  const int hw = h * w, k = static_cast<int>(ws.top_lanes.size());
  const auto lw = W("raster_long.weight"), lb = W("raster_long.bias");
  const auto tw = W("raster_lat.weight"), tb = W("raster_lat.bias");
  std::vector<std::vector<double>> rf(k * hw, std::vector<double>(Rc));
  for (int i = 0; i < k; ++i) {
    const int lane = ws.top_lanes[i];
    auto lin = [&](const std::vector<float>& wt, const std::vector<float>& b, int o) {
      double s = b[o];
      for (int c = 0; c < C; ++c) s += double(wt[o * C + c]) * ws.graph2(lane, c);
      return s;
    };
    for (int a = 0; a < h; ++a)
      for (int b = 0; b < w; ++b)
        for (int ch = 0; ch < Rc; ++ch)
          rf[i * hw + a * w + b][ch] = std::max(0.0, lin(lw, lb, a * Rc + ch) + lin(tw, tb, b * Rc + ch));
  }
  return rf;
}

// Window 3 of the fixture through the forward, with the weights it ran on (the fixture's seed 3),
// for the scalar references of the raster steps.
struct RasterCase {
  Features f;
  Workspace ws;
  WeightsFile wf;
};
RasterCase raster_case(const Fixture& fx) {
  RasterCase rc{fx.features(3), Workspace{}, WeightsFile::from_tensors(fx.cfg, Model::random_tensors(fx.cfg, 3))};
  EXPECT_EQ(fx.cfg.cell_hidden, rc.wf.config().cell_hidden);
  fx.forward(rc.f, rc.ws);
  return rc;
}

// Steps 8 and 10 recomputed from ws.graph2 with scalar loops.
TEST(Model, LaneScoresAndRasterFeaturesMatchScalarReference) {
  const Fixture& fx = fixture();
  const ModelConfig& cfg = fx.cfg;
  const RasterCase rc = raster_case(fx);
  const auto& [f, ws, wf] = rc;
  const auto ls_w = wf.at("lane_score.weight").data, ls_b = wf.at("lane_score.bias").data;
  for (int l = 0; l < f.num_lanes; ++l) {
    double s = ls_b[0];
    for (int c = 0; c < cfg.channels; ++c) s += double(ls_w[c]) * ws.graph2(l, c);
    EXPECT_NEAR(ws.lane_scores[l], sigmoid(s), 1e-5);
  }
  const auto rf = reference_raster_features(cfg, wf, ws);
  ASSERT_FALSE(rf.empty());
  for (size_t i = 0; i < rf.size(); ++i)
    for (int ch = 0; ch < cfg.raster_channels; ++ch) ASSERT_NEAR(ws.cell_feats(i, ch), rf[i][ch], 1e-4);
}

// Steps 11-13 recomputed from the reference Rf with scalar loops and std::map pixel accumulation.
void check_image_connection_cell_head_and_heatmap(const Fixture& fx) {
  const ModelConfig& cfg = fx.cfg;
  const RasterCase rc = raster_case(fx);
  const Workspace& ws = rc.ws;  // the features are not read here
  const WeightsFile& wf = rc.wf;
  auto W = [&](const std::string& n) { return wf.at(n).data; };
  const int Rc = cfg.raster_channels;
  const auto rf = reference_raster_features(cfg, wf, ws);
  const int n = static_cast<int>(rf.size());
  // 11. per-pixel mean and count, image_proj, ReLU
  std::map<int, std::vector<double>> sum;
  std::map<int, int> count;
  for (int i = 0; i < n; ++i) {
    const int p = ws.cells.pixel[i];
    if (p < 0) continue;
    auto& v = sum[p];
    v.resize(Rc, 0.0);
    for (int ch = 0; ch < Rc; ++ch) v[ch] += rf[i][ch];
    ++count[p];
  }
  ASSERT_FALSE(sum.empty());
  const auto iw = W("image_proj.weight"), ib = W("image_proj.bias");
  std::map<int, std::vector<double>> i2;
  for (auto& [p, v] : sum) {
    std::vector<double> out(Rc);
    for (int o = 0; o < Rc; ++o) {
      double s = ib[o] + double(iw[o * (Rc + 1) + Rc]) * count[p];
      for (int ch = 0; ch < Rc; ++ch) s += double(iw[o * (Rc + 1) + ch]) * v[ch] / count[p];
      out[o] = std::max(0.0, s);
    }
    i2[p] = out;
  }
  // 12. cell head
  const auto hw_ = W("cell_hidden.weight"), hb = W("cell_hidden.bias");
  const auto ow = W("cell_out.weight"), ob = W("cell_out.bias");
  const int in_dim = 2 * Rc + 6;
  std::map<int, double> prob_sum;
  for (int i = 0; i < n; ++i) {
    std::vector<double> x(in_dim, 0.0);
    for (int ch = 0; ch < Rc; ++ch) x[ch] = rf[i][ch];
    const int p = ws.cells.pixel[i];
    if (p >= 0)
      for (int ch = 0; ch < Rc; ++ch) x[Rc + ch] = i2[p][ch];
    for (int g = 0; g < 6; ++g) x[2 * Rc + g] = ws.cells.geom(i, g);
    double o = ob[0];
    for (int j = 0; j < cfg.cell_hidden; ++j) {
      double s = hb[j];
      for (int e = 0; e < in_dim; ++e) s += double(hw_[j * in_dim + e]) * x[e];
      o += double(ow[j]) * std::max(0.0, s);
    }
    const double prob = sigmoid(o);
    EXPECT_NEAR(ws.cell_prob(i, 0), prob, 1e-5) << i;
    if (p >= 0) prob_sum[p] += prob;
  }
  // 13. heatmap: mean over the cells of a pixel; support exactly the pixels cells fall in
  std::vector<int> expected_support;
  for (auto& [p, s] : prob_sum) expected_support.push_back(p);
  EXPECT_EQ(ws.heatmap.support, expected_support);  // ascending, no duplicates
  double total = 0, support_total = 0;
  for (float v : ws.heatmap.values) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
    total += v;
  }
  for (int p : ws.heatmap.support) {
    EXPECT_NEAR(ws.heatmap.values[p], prob_sum[p] / count[p], 1e-5);
    support_total += ws.heatmap.values[p];
  }
  EXPECT_NEAR(total, support_total, 1e-6 * total);  // zero outside the support
  EXPECT_EQ(static_cast<int>(ws.heatmap.values.size()), cfg.heatmap_pixels());
}

// The default config's cell head runs in the cell-head kernel (kernels/cell_head.hpp).
TEST(Model, ImageConnectionCellHeadAndHeatmapMatchScalarReference) {
  ASSERT_TRUE(kernels::CellHeadWeights::fits(ModelConfig{}.cell_hidden, kernels::panel_width()));
  check_image_connection_cell_head_and_heatmap(fixture());
}

// A cell head too wide for the kernel's registers runs as the three layers; same results.
TEST(Model, WideCellHeadTakesTheLayerPathWithTheSameResults) {
  ModelConfig cfg;
  cfg.cell_hidden = kernels::CellHeadWeights::kMaxVectors * 16 + 3;
  ASSERT_FALSE(kernels::CellHeadWeights::fits(cfg.cell_hidden, kernels::panel_width()));
  const Fixture wide(3, cfg);
  check_image_connection_cell_head_and_heatmap(wide);
}

TEST(Model, DeterministicAndSeedDependent) {
  const Fixture& fx = fixture();
  Features f = fx.features(1);
  Workspace a, b;
  fx.forward(f, a);
  fx.forward(f, b);
  fx.forward(f, b);  // reused workspace gives the same
  EXPECT_EQ(a.top_lanes, b.top_lanes);
  EXPECT_EQ(a.heatmap.support, b.heatmap.support);
  EXPECT_EQ(a.heatmap.values, b.heatmap.values);

  const ModelConfig& cfg = fx.cfg;
  auto t1 = Model::random_tensors(cfg, 7), t2 = Model::random_tensors(cfg, 7),
       t3 = Model::random_tensors(cfg, 8);
  EXPECT_EQ(t1.at("graph1.2.pred.weight").data, t2.at("graph1.2.pred.weight").data);
  EXPECT_NE(t1.at("graph1.2.pred.weight").data, t3.at("graph1.2.pred.weight").data);
  const auto& norm = t1.at("l2a.norm.weight").data;
  EXPECT_TRUE(std::all_of(norm.begin(), norm.end(), [](float v) { return v == 1.0f; }));
  const auto& wl = t1.at("ego2lanes.weight").data;  // fan_in 2C
  const float bound = 1.0f / std::sqrt(2.0f * cfg.channels);
  EXPECT_LE(*std::max_element(wl.begin(), wl.end()), bound);
  EXPECT_GE(*std::min_element(wl.begin(), wl.end()), -bound);
  EXPECT_GT(*std::max_element(wl.begin(), wl.end()), 0.9f * bound);
}

TEST(Model, CompleteEndsAtTheEndPointAndMatchesMlp) {
  const Fixture& fx = fixture();
  const ModelConfig& cfg = fx.cfg;
  Features f = fx.features(0);
  std::vector<EndPoint> ends(3);
  ends[0].x = 25.0; ends[0].y = 1.5;
  ends[1].x = -3.0; ends[1].y = 10.0;
  ends[2].x = 7.0;  ends[2].y = -4.0;
  std::vector<Eigen::MatrixX2d> out;
  fx.model->complete(f, ends, 2, out);
  ASSERT_EQ(out.size(), 2u);
  WeightsFile wf = WeightsFile::from_tensors(cfg, Model::random_tensors(cfg, 3));
  const int Th = cfg.hist_steps, T = cfg.future_steps, H = cfg.mlp_hidden;
  const double s = cfg.feature_scale;
  for (int e = 0; e < 2; ++e) {
    ASSERT_EQ(out[e].rows(), T);
    EXPECT_EQ(out[e](T - 1, 0), ends[e].x);
    EXPECT_EQ(out[e](T - 1, 1), ends[e].y);
    std::vector<double> x(3 * Th + 2);
    for (int i = 0; i < 3 * Th; ++i) x[i] = f.target_hist[i];
    x[3 * Th] = ends[e].x * s;
    x[3 * Th + 1] = ends[e].y * s;
    auto layer = [&](const std::string& name, const std::vector<double>& in, int outs, bool relu) {
      const auto& wt = wf.at(name + ".weight").data;
      const auto& b = wf.at(name + ".bias").data;
      std::vector<double> y(outs);
      for (int o = 0; o < outs; ++o) {
        double v = b[o];
        for (size_t i = 0; i < in.size(); ++i) v += double(wt[o * in.size() + i]) * in[i];
        y[o] = relu ? std::max(0.0, v) : v;
      }
      return y;
    };
    auto y = layer("traj_mlp.2", layer("traj_mlp.1", layer("traj_mlp.0", x, H, true), H, true), 2 * T, false);
    for (int t = 0; t + 1 < T; ++t) {
      EXPECT_NEAR(out[e](t, 0), y[2 * t] / s, 1e-4);
      EXPECT_NEAR(out[e](t, 1), y[2 * t + 1] / s, 1e-4);
    }
  }
  EXPECT_THROW(fx.model->complete(f, ends, 4, out), InputError);
}

TEST(Model, NoHeapAllocationAfterFirstForward) {
  if (!GOHOME_COUNTS_ALLOCATIONS) GTEST_SKIP() << "AddressSanitizer build: allocations are not counted";
  const Fixture& fx = fixture();
  Features f0 = fx.features(0), f1 = fx.features(5);
  Workspace ws;
  std::vector<EndPoint> ends(6);
  for (int i = 0; i < 6; ++i) ends[i].x = 3.0 * i;
  std::vector<Eigen::MatrixX2d> out;
  fx.forward(f0, ws);
  fx.model->complete(f0, ends, 6, out);

  g_allocations = 0;
  g_counting = true;
  fx.forward(f1, ws);  // another target: other sizes inside
  fx.forward(f0, ws);
  fx.model->complete(f1, ends, 6, out);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);

  // The counter does count (guards against a silently disabled hook).
  g_counting = true;
  { Workspace fresh; fx.forward(f0, fresh); }
  g_counting = false;
  EXPECT_GT(g_allocations.load(), 0);
}

TEST(Model, RejectsBadFeatures) {
  const Fixture& fx = fixture();
  Features f = fx.features(0);
  Workspace ws;
  Features none = f;
  none.num_agents = 0;
  EXPECT_THROW(fx.model->rank(none, ws), InputError);
  Features many = f;
  many.num_lanes = fx.cfg.max_lanes + 1;
  EXPECT_THROW(fx.model->rank(many, ws), InputError);
  Features bad_rel = f;
  bad_rel.relations[kSucc].push_back({0, f.num_lanes});
  EXPECT_THROW(fx.model->rank(bad_rel, ws), InputError);
}

// heatmap() reads what rank() left in the workspace: without it, or with the cells of other
// lanes, it refuses instead of mixing stale rows into a heatmap.
TEST(Model, HeatmapNeedsTheRankAndItsCells) {
  const Fixture& fx = fixture();
  Features f = fx.features(2);
  Workspace fresh;
  RasterCells cells;
  EXPECT_THROW(fx.model->heatmap(cells, fresh), InputError);

  Workspace ws;
  fx.model->rank(f, ws);
  const int k = static_cast<int>(ws.top_lanes.size());
  ASSERT_GT(k, 1);
  fx.featurizer->raster_cells(fx.graph, f, ws.top_lanes.data(), k - 1, cells);  // one lane short
  EXPECT_THROW(fx.model->heatmap(cells, ws), InputError);

  fx.model->rank(f, ws);
  fx.featurizer->raster_cells(fx.graph, f, ws.top_lanes.data(), k, cells);
  fx.model->heatmap(cells, ws);
  EXPECT_FALSE(ws.heatmap.support.empty());
  EXPECT_THROW(fx.model->heatmap(cells, ws), InputError);  // one heatmap per rank

  // Another model's workspace holds activations of other weights and sizes.
  ModelConfig small = fx.cfg;
  small.top_k = 4;
  Model other(WeightsFile::from_tensors(small, Model::random_tensors(small, 5)));
  fx.model->rank(f, ws);
  EXPECT_THROW(other.heatmap(cells, ws), InputError);
}

TEST(Model, RejectsMisshapedWeights) {
  ModelConfig cfg;
  auto t = Model::random_tensors(cfg, 1);
  t["cell_out.weight"].shape = {16, 1};
  EXPECT_THROW(Model(WeightsFile::from_tensors(cfg, t)), WeightsError);
}

// lane_frame "lane": rank() with the map's piece encodings (encode_pieces, once per map) gives
// what it gives encoding each target's lane_local, allocates nothing after the first call, and
// refuses encodings of another map; a lane_frame "target" model has no per-map encoding.
TEST(Model, LaneFramePerMapEncodingsEqualPerTargetOnes) {
  ModelConfig cfg;
  cfg.lane_frame = "lane";
  const LaneGraph graph = LaneGraph::build(road_lanelets(), cfg);
  const std::vector<Agent> agents = road_agents(10);
  const Featurizer fz(cfg);
  const Model model(WeightsFile::from_tensors(cfg, Model::random_tensors(cfg, 5)));
  ASSERT_TRUE(model.encodes_lanes_per_map());
  RowMatrixXf pieces;
  model.encode_pieces(graph, pieces);
  ASSERT_EQ(pieces.rows(), static_cast<Eigen::Index>(graph.pieces().size()));
  Features f0, f1;
  fz.featurize(graph, agents, 0, 1.1, f0);
  fz.featurize(graph, agents, 4, 1.1, f1);
  ASSERT_GE(f0.num_lanes, 100);
  Workspace per_target, per_map;
  for (const Features* f : {&f0, &f1}) {
    model.rank(*f, per_target);
    model.rank(*f, per_map, &pieces);
    const int L = f->num_lanes;
    EXPECT_LT((per_target.lane_enc.topRows(L) - per_map.lane_enc.topRows(L)).cwiseAbs().maxCoeff(), 1e-5f);
    EXPECT_LT((per_target.lane_scores.head(L) - per_map.lane_scores.head(L)).cwiseAbs().maxCoeff(), 1e-6f);
    EXPECT_EQ(per_target.top_lanes, per_map.top_lanes);
  }
  // Another target's lanes in another order: the encodings are the pieces', not the slots'.
  EXPECT_NE(f0.lane_piece[0], f1.lane_piece[0]);
  if (GOHOME_COUNTS_ALLOCATIONS) {
    g_allocations = 0;
    g_counting = true;
    model.rank(f0, per_map, &pieces);
    model.rank(f1, per_target);
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0);
  }
  const RowMatrixXf short_map = pieces.topRows(3);
  EXPECT_THROW(model.rank(f0, per_map, &short_map), InputError);
  // Featurized without lane_local (as the Predictor does): the per-map path ranks the same, the
  // per-target path refuses rather than encode stale rows.
  Features skipped;
  fz.featurize(graph, agents, 0, 1.1, skipped, LaneLocal::kSkip);
  EXPECT_FALSE(skipped.lane_local_valid);
  EXPECT_TRUE(f0.lane_local_valid);
  Workspace from_skipped;
  model.rank(skipped, from_skipped, &pieces);
  model.rank(f0, per_map, &pieces);
  EXPECT_EQ(from_skipped.top_lanes, per_map.top_lanes);
  EXPECT_EQ((from_skipped.lane_scores.head(f0.num_lanes) - per_map.lane_scores.head(f0.num_lanes)).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_THROW(model.rank(skipped, from_skipped), InputError);
  fz.featurize(graph, agents, 4, 1.1, f1, LaneLocal::kSkip);  // a filled Features, reused: no stale rows
  EXPECT_THROW(model.rank(f1, per_target), InputError);
  ModelConfig target_cfg;
  const Model target(WeightsFile::from_tensors(target_cfg, Model::random_tensors(target_cfg, 5)));
  EXPECT_FALSE(target.encodes_lanes_per_map());
  EXPECT_THROW(target.encode_pieces(graph, pieces), ConfigError);
}
