// The GOHOME forward pass (docs/architecture.md, "Forward", steps 1-13) on the layers of
// layers.hpp: rank() runs steps 1-9, heatmap() steps 10-13. Every buffer is sized for the
// config's maxima on the first rank() with a given Workspace; later calls allocate nothing.
#include "gohome/model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <random>
#include <type_traits>

#include "gohome/errors.hpp"
#include "gohome/kernels/cell_head.hpp"
#include "gohome/layers.hpp"
#include "gohome/projection.hpp"

namespace gohome {

using Eigen::Index;
using nn::RowVectorXf;

namespace {
// complete() works on stack vectors of at most this many values per layer.
constexpr int kMaxMlpWidth = 1024;
using StackVector = Eigen::Matrix<float, Eigen::Dynamic, 1, 0, kMaxMlpWidth, 1>;

// The sizes a Workspace was built for.
std::array<int, 13> workspace_key(const ModelConfig& c) {
  return {c.channels,      c.max_lanes,       c.max_agents,   c.top_k,
          c.lane_points,   c.hist_steps,      c.raster_rows(), c.raster_cols(),
          c.raster_channels, c.cell_hidden,   c.heatmap_rows, c.heatmap_cols,
          c.lane_frame == "lane" ? 1 : 0};
}
}  // namespace

struct Model::Impl {
  nn::SequenceEncoder lane_enc, traj_enc;
  std::array<nn::GraphConv, 4> graph1, graph2;
  nn::MultiHeadAttention l2a, a2a;
  nn::Linear ego2lanes, lane_score, raster_long, raster_lat, image_proj, cell_hidden, cell_out;
  std::array<nn::Linear, 3> traj_mlp;
  bool lane_frame = false;  // lane_frame "lane": pose embedding and join after the lane encoder
  std::array<nn::Linear, 2> lane_pose;
  nn::Linear lane_join;
  // Packed once for the product kernel (layers.hpp, PackedMatrix); each Linear packs its own.
  nn::PackedMatrix ego_lanes_packed;  // ego2lanes.weight[:, :C]
  // cell_hidden, cell_out and the sigmoid in one kernel (kernels/cell_head.hpp); empty where the
  // config's sizes do not fit it, and heatmap() then runs them as three layers.
  kernels::CellHeadWeights cell_head;
  HeatmapGeometry geometry;
};

struct Workspace::Scratch {
  std::array<int, 13> key{};
  bool ranked = false;      // rank() filled the activations that heatmap() reads
  int ranked_lanes = 0;     // num_lanes of that rank()
  nn::SequenceScratch lanes, agents;
  nn::GraphScratch graph;
  nn::AttentionScratch attention;
  RowMatrixXf ego_row;      // (1, C): A_0 Wego[:, C:]^T + b
  RowMatrixXf lane_join_in; // (L, 2C) lane_frame "lane": [encoding in the lane's frame, pose embedding]
  RowMatrixXf lane_pose_h;  // (L, C)
  std::vector<int> order;   // (max_lanes) lane indices for the top-k
  RowMatrixXf top_enc;      // (top_k, C) graph2 rows of the top lanes
  RowMatrixXf raster_long;  // (top_k, h*Rc)
  RowMatrixXf raster_lat;   // (top_k, w*Rc)
  RowMatrixXf pixel_in;     // (top_k*h*w, Rc+1): [mean R_features, count] per touched pixel
  RowMatrixXf cell_in;      // (top_k*h*w, 2Rc+6)
  RowMatrixXf cell_hidden;  // (top_k*h*w, cell_hidden)
  std::vector<int32_t> cell_slot;  // (top_k*h*w) the image slot of each cell's pixel, -1 none
  std::vector<float> slot_prob;    // (top_k*h*w) sum of the cell probabilities per image slot
  SparseImage image;        // Rc channels
};

namespace {

void prepare(const ModelConfig& cfg, Workspace& ws) {
  const auto key = workspace_key(cfg);
  if (ws.scratch && ws.scratch->key == key) return;
  if (!ws.scratch) ws.scratch = std::make_shared<Workspace::Scratch>();
  Workspace::Scratch& s = *ws.scratch;
  const int C = cfg.channels, L = cfg.max_lanes, N = cfg.max_agents, K = cfg.top_k;
  const int Rc = cfg.raster_channels, cells = K * cfg.raster_cells();
  s.key = key;
  ws.lane_enc.resize(L, C);
  ws.graph1.resize(L, C);
  ws.agent_enc.resize(N, C);
  ws.agents.resize(N, C);
  ws.graph2.resize(L, C);
  ws.lane_scores.resize(L);
  ws.top_lanes.clear();
  ws.top_lanes.reserve(K);
  ws.cell_feats.resize(cells, Rc);
  ws.cell_prob.resize(cells, 1);
  ws.heatmap.support.reserve(cells);
  s.lanes.reserve(cfg.lane_points, L, kLanePointDim, C);
  s.agents.reserve(cfg.hist_steps, N, kAgentStepDim, C);
  s.graph.reserve(L, C);
  s.attention.reserve(N, std::max(L, N), C);
  s.ego_row.resize(1, C);
  if (cfg.lane_frame == "lane") {
    s.lane_join_in.resize(L, 2 * C);
    s.lane_pose_h.resize(L, C);
  }
  s.order.resize(L);
  s.top_enc.resize(K, C);
  s.raster_long.resize(K, cfg.raster_rows() * Rc);
  s.raster_lat.resize(K, cfg.raster_cols() * Rc);
  s.pixel_in.resize(cells, Rc + 1);
  s.cell_in.resize(cells, 2 * Rc + kCellGeomDim);
  s.cell_hidden.resize(cells, cfg.cell_hidden);
  s.cell_slot.resize(cells);
  s.slot_prob.resize(cells);
  s.image.reset(cfg.heatmap_pixels(), Rc);
}

void check_features(const ModelConfig& cfg, const Features& f) {
  auto bad = [](const std::string& what) { throw InputError("model rank: " + what); };
  if (f.num_lanes < 0 || f.num_lanes > cfg.max_lanes)
    bad("num_lanes " + std::to_string(f.num_lanes) + " outside [0, max_lanes " +
        std::to_string(cfg.max_lanes) + "]");
  if (f.num_agents < 1 || f.num_agents > cfg.max_agents)
    bad("num_agents " + std::to_string(f.num_agents) + " outside [1, max_agents " +
        std::to_string(cfg.max_agents) + "] (agent 0 is the target)");
  if (f.lane_points.rows() < f.num_lanes || f.lane_points.cols() != cfg.lane_points * kLanePointDim)
    bad("lane_points is " + std::to_string(f.lane_points.rows()) + "x" +
        std::to_string(f.lane_points.cols()) + ", need >= num_lanes rows of lane_points*5");
  if (f.agent_feats.rows() < f.num_agents || f.agent_feats.cols() != cfg.hist_steps * kAgentStepDim)
    bad("agent_feats is " + std::to_string(f.agent_feats.rows()) + "x" +
        std::to_string(f.agent_feats.cols()) + ", need >= num_agents rows of hist_steps*6");
  if (static_cast<int>(f.lane_piece.size()) < f.num_lanes)
    bad("lane_piece has " + std::to_string(f.lane_piece.size()) + " entries for " +
        std::to_string(f.num_lanes) + " lanes");
}

float uniform01(std::mt19937& rng) { return static_cast<float>(rng() >> 8) * (1.0f / 16777216.0f); }

}  // namespace

Model::Model(const WeightsFile& file) : cfg_(file.config()) {
  cfg_.validate();
  check_tensors(cfg_, file.tensors());
  const int C = cfg_.channels, Rc = cfg_.raster_channels;
  if (cfg_.mlp_hidden > kMaxMlpWidth || 2 * cfg_.future_steps > kMaxMlpWidth ||
      kTargetStepDim * cfg_.hist_steps + 2 > kMaxMlpWidth)
    throw ConfigError("model config: traj_mlp layers wider than " + std::to_string(kMaxMlpWidth) +
                      " are not supported");
  const auto& t = file.tensors();
  auto impl = std::make_shared<Impl>();
  impl->lane_enc = nn::SequenceEncoder::load(t, "lane_enc", kLanePointDim, C);
  impl->lane_frame = cfg_.lane_frame == "lane";
  if (impl->lane_frame) {
    impl->lane_pose[0] = nn::Linear::load(t, "lane_pose.0", C, cfg_.lane_points * kLanePointDim);
    impl->lane_pose[1] = nn::Linear::load(t, "lane_pose.1", C, C);
    impl->lane_join = nn::Linear::load(t, "lane_join", C, 2 * C);
  }
  impl->traj_enc = nn::SequenceEncoder::load(t, "traj_enc", kAgentStepDim, C);
  for (int i = 0; i < 4; ++i) {
    impl->graph1[i] = nn::GraphConv::load(t, "graph1." + std::to_string(i), C);
    impl->graph2[i] = nn::GraphConv::load(t, "graph2." + std::to_string(i), C);
  }
  impl->l2a = nn::MultiHeadAttention::load(t, "l2a", C, cfg_.num_heads);
  impl->a2a = nn::MultiHeadAttention::load(t, "a2a", C, cfg_.num_heads);
  // ego2lanes and traj_mlp are read through their weights (the lane half of ego2lanes packed on
  // its own below, the completion as matrix-vector products): no packed copy of the whole.
  impl->ego2lanes = nn::Linear::load(t, "ego2lanes", C, 2 * C, true, /*pack=*/false);
  impl->lane_score = nn::Linear::load(t, "lane_score", 1, C);
  impl->raster_long = nn::Linear::load(t, "raster_long", cfg_.raster_rows() * Rc, C);
  impl->raster_lat = nn::Linear::load(t, "raster_lat", cfg_.raster_cols() * Rc, C);
  impl->image_proj = nn::Linear::load(t, "image_proj", Rc, Rc + 1);
  const bool cell_kernel = kernels::CellHeadWeights::fits(cfg_.cell_hidden, kernels::panel_width()) &&
                           Rc <= kernels::kCellHeadMaxFeatDim;
  impl->cell_hidden = nn::Linear::load(t, "cell_hidden", cfg_.cell_hidden, 2 * Rc + kCellGeomDim, true,
                                       /*pack=*/!cell_kernel);
  impl->cell_out = nn::Linear::load(t, "cell_out", 1, cfg_.cell_hidden);
  impl->traj_mlp[0] = nn::Linear::load(t, "traj_mlp.0", cfg_.mlp_hidden,
                                       kTargetStepDim * cfg_.hist_steps + 2, true, /*pack=*/false);
  impl->traj_mlp[1] = nn::Linear::load(t, "traj_mlp.1", cfg_.mlp_hidden, cfg_.mlp_hidden, true, false);
  impl->traj_mlp[2] = nn::Linear::load(t, "traj_mlp.2", 2 * cfg_.future_steps, cfg_.mlp_hidden, true, false);
  impl->ego_lanes_packed = nn::PackedMatrix(impl->ego2lanes.weight.leftCols(C));
  impl->geometry = HeatmapGeometry::from_config(cfg_);
  if (cell_kernel)
    impl->cell_head = kernels::CellHeadWeights(impl->cell_hidden.weight.data(), impl->cell_hidden.bias.data(),
                                               impl->cell_out.weight.data(), impl->cell_out.bias(0),
                                               cfg_.cell_hidden, 2 * Rc + kCellGeomDim);
  impl_ = std::move(impl);
}

std::map<std::string, Tensor> Model::random_tensors(const ModelConfig& cfg, unsigned seed) {
  const auto specs = expected_tensors(cfg);
  auto ends_with = [](const std::string& s, const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
  };
  // torch's default ranges: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for a layer's weight and bias,
  // U(-1/sqrt(hidden), 1/sqrt(hidden)) for GRUs; LayerNorm weight 1, bias 0.
  std::map<std::string, int64_t> fan_in;
  for (const auto& s : specs)
    if (ends_with(s.name, ".weight") && s.shape.size() >= 2) {
      int64_t f = 1;
      for (size_t d = 1; d < s.shape.size(); ++d) f *= s.shape[d];
      fan_in[s.name.substr(0, s.name.size() - 7)] = f;
    }
  std::mt19937 rng(seed);
  std::map<std::string, Tensor> out;
  for (const auto& s : specs) {
    Tensor t;
    t.shape = s.shape;
    t.data.resize(static_cast<size_t>(t.numel()));
    if (ends_with(s.name, "norm.weight")) {
      std::fill(t.data.begin(), t.data.end(), 1.0f);
    } else if (ends_with(s.name, "norm.bias")) {
      std::fill(t.data.begin(), t.data.end(), 0.0f);
    } else {
      int64_t f = 1;
      if (s.name.find(".ugru.") != std::string::npos) {
        f = cfg.channels;
      } else {
        const std::string prefix = s.name.substr(0, s.name.rfind('.'));
        f = fan_in.at(prefix);
      }
      const float bound = 1.0f / std::sqrt(static_cast<float>(f));
      for (float& v : t.data) v = bound * (2.0f * uniform01(rng) - 1.0f);
    }
    out.emplace(s.name, std::move(t));
  }
  return out;
}

void Model::encode_pieces(const LaneGraph& graph, RowMatrixXf& out) const {
  if (!impl_->lane_frame)
    throw ConfigError("encode_pieces: the model's lane_frame is \"" + cfg_.lane_frame +
                      "\"; only \"lane\" encodes lanes per map");
  const int n = static_cast<int>(graph.pieces().size()), C = cfg_.channels, P = cfg_.lane_points;
  const int chunk = std::max(1, cfg_.max_lanes);
  out.resize(n, C);
  const Featurizer fz(cfg_);
  RowMatrixXf local(std::min(n, chunk), P * kLanePointDim);
  nn::SequenceScratch scratch;
  scratch.reserve(P, chunk, kLanePointDim, C);
  for (int a = 0; a < n; a += chunk) {
    const int b = std::min(n, a + chunk);
    for (int q = a; q < b; ++q) fz.piece_local_points(graph, q, local.row(q - a).data());
    impl_->lane_enc.apply(local.topRows(b - a), P, scratch, out.middleRows(a, b - a));
  }
}

void Model::rank(const Features& f, Workspace& ws, const RowMatrixXf* piece_encodings) const {
  check_features(cfg_, f);
  prepare(cfg_, ws);
  const Impl& m = *impl_;
  Workspace::Scratch& s = *ws.scratch;
  const int L = f.num_lanes, N = f.num_agents, C = cfg_.channels;
  s.ranked = false;  // until the top-k below is written

  // 1-2. encoders
  auto lane_enc = ws.lane_enc.topRows(L);
  auto agent_enc = ws.agent_enc.topRows(N);
  if (m.lane_frame) {
    // [E, ReLU(Wp1 ReLU(Wp0 q + b0) + b1)] Wj^T + bj: E in the lane's own frame, q its
    // lane_points row in the target frame (where it lies).
    auto join_in = s.lane_join_in.topRows(L);
    if (piece_encodings != nullptr) {
      for (int l = 0; l < L; ++l) {
        const int q = f.lane_piece[l];
        if (q < 0 || q >= piece_encodings->rows() || piece_encodings->cols() != C)
          throw InputError("model rank: lane " + std::to_string(l) + " is piece " + std::to_string(q) +
                           ", outside the " + std::to_string(piece_encodings->rows()) +
                           " piece encodings given (encode_pieces of another map?)");
        join_in.row(l).head(C) = piece_encodings->row(q);
      }
    } else {
      if (!f.lane_local_valid || f.lane_local.rows() < L || f.lane_local.cols() != cfg_.lane_points * kLanePointDim)
        throw InputError("model rank: lane_frame \"lane\" needs lane_local (featurize with this config, "
                         "LaneLocal::kFill) or the map's piece encodings");
      m.lane_enc.apply(f.lane_local.topRows(L), cfg_.lane_points, s.lanes, join_in.leftCols(C));
    }
    auto pose_h = s.lane_pose_h.topRows(L);
    m.lane_pose[0].apply(f.lane_points.topRows(L), pose_h, /*relu=*/true);
    m.lane_pose[1].apply(pose_h, join_in.rightCols(C), /*relu=*/true);
    m.lane_join.apply(join_in, lane_enc);
  } else {
    m.lane_enc.apply(f.lane_points.topRows(L), cfg_.lane_points, s.lanes, lane_enc);
  }
  m.traj_enc.apply(f.agent_feats.topRows(N), cfg_.hist_steps, s.agents, agent_enc);

  // 3. GraphEncoder1
  auto g1 = ws.graph1.topRows(L);
  m.graph1[0].apply(lane_enc, f.relations, g1, s.graph);
  for (int i = 1; i < 4; ++i) m.graph1[i].apply(g1, f.relations, g1, s.graph);

  // 4-5. Lanes2Agents, Agents2Agents
  auto agents = ws.agents.topRows(N);
  m.l2a.apply(agent_enc, g1, nullptr, agents, s.attention);
  m.a2a.apply(agents, agents, nullptr, agents, s.attention);

  // 6. Ego2Lanes: [F, A_0] Wego^T = F Wego[:, :C]^T + A_0 Wego[:, C:]^T
  auto g2 = ws.graph2.topRows(L);
  const auto& wego = m.ego2lanes.weight;
  nn::matmul_nt(agents.topRows(1), wego.rightCols(C), s.ego_row);
  s.ego_row += m.ego2lanes.bias;
  nn::gemm_packed(g1, m.ego_lanes_packed, s.ego_row.data(), g2, false, /*relu=*/true);

  // 7. GraphEncoder2
  for (int i = 0; i < 4; ++i) m.graph2[i].apply(g2, f.relations, g2, s.graph);

  // 8. lane scores
  Eigen::Map<RowMatrixXf> scores(ws.lane_scores.data(), L, 1);
  m.lane_score.apply(g2, scores);
  nn::sigmoid(scores);
  if (!scores.allFinite())  // NaN would break the ranking below
    throw InputError("model rank: lane scores are not finite (non-finite features or weights)");

  // 9. top-k: highest score first, ties to the lower index
  const int k = std::min(cfg_.top_k, L);
  std::iota(s.order.begin(), s.order.begin() + L, 0);
  const float* sc = ws.lane_scores.data();
  std::partial_sort(s.order.begin(), s.order.begin() + k, s.order.begin() + L,
                    [sc](int a, int b) { return sc[a] > sc[b] || (sc[a] == sc[b] && a < b); });
  ws.top_lanes.assign(s.order.begin(), s.order.begin() + k);
  s.ranked = true;
  s.ranked_lanes = L;
}

namespace {

// Step 10 of heatmap(): Rf[i, a, b] = ReLU(long_i[a] + lat_i[b]) for the k top lanes, written to
// cell_feats and, for the layer path of the cell head (kToCellIn), to the first Rc columns of its
// input at once. Rc = 8 (the default) as a compile-time width so that the channel loop is one
// vector operation.
template <int kFixedRc, bool kToCellIn>
void raster_features(const RowMatrixXf& rlong, const RowMatrixXf& rlat, int k, int h, int w, int Rc,
                     RowMatrixXf& cell_feats, RowMatrixXf& cell_in) {
  const int rc = kFixedRc ? kFixedRc : Rc;
  const int hw = h * w;
  for (int i = 0; i < k; ++i) {
    const float* lat = &rlat(i, 0);
    for (int a = 0; a < h; ++a) {
      const float* lon = &rlong(i, a * rc);
      for (int b = 0; b < w; ++b) {
        const int cell = i * hw + a * w + b;
        float* feat = &cell_feats(cell, 0);
        if constexpr (kToCellIn) {
          float* in = &cell_in(cell, 0);
          for (int c = 0; c < rc; ++c) in[c] = feat[c] = std::max(0.0f, lon[c] + lat[b * rc + c]);
        } else {
          for (int c = 0; c < rc; ++c) feat[c] = std::max(0.0f, lon[c] + lat[b * rc + c]);
        }
      }
    }
  }
}

// Step 11: the image connection. The mean R_features of each pixel and its cell count go through
// image_proj and ReLU (I2), which stays in the image's slots; s.cell_slot[i] names cell i's slot.
// gather (the layer path of the cell head) also copies I2 to columns [Rc, 2Rc) of each cell's row
// of cell_in. s.image keeps the pixels' cell counts and touched list for step 13.
void image_connection(const int32_t* pixel, int n, int image_pixels, int Rc, const nn::Linear& proj,
                      const RowMatrixXf& cell_feats, Workspace::Scratch& s, bool gather) {
  using ConstRcVec = Eigen::Map<const Eigen::RowVectorXf>;
  s.image.reset(image_pixels, Rc);
  s.image.scatter_add(pixel, cell_feats.data(), n, Rc, s.cell_slot.data());
  s.image.finalize_mean();
  // Pixel rows in the image's slot order: its storage is contiguous in that order.
  const int T = s.image.num_slots();
  for (int t = 0; t < T; ++t) {
    s.pixel_in.row(t).head(Rc) = ConstRcVec(s.image.slot_data(t), Rc);
    s.pixel_in(t, Rc) = s.image.slot_count(t);
  }
  // I2 replaces the means in the image's storage (slot-major rows of Rc).
  Eigen::Map<RowMatrixXf> image_rows(s.image.slot_data(0), T, Rc);
  proj.apply(s.pixel_in.topRows(T), image_rows, /*relu=*/true);
  if (gather) s.image.gather(pixel, n, s.cell_in.data() + Rc, static_cast<int>(s.cell_in.cols()));
}

// Step 13: the heatmap is the mean cell probability per pixel, over the cells and slots of step 11
// (whose touched list and counts serve again): the sums gather per slot in cell order, and each
// touched pixel is written once.
void mean_per_slot(const int32_t* cell_slot, int n, const RowMatrixXf& cell_prob, const SparseImage& image,
                   std::vector<float>& slot_prob, Heatmap& heatmap) {
  const int T = image.num_slots();
  std::fill_n(slot_prob.begin(), T, 0.0f);
  for (int i = 0; i < n; ++i)
    if (cell_slot[i] >= 0) slot_prob[cell_slot[i]] += cell_prob(i, 0);
  float* values = heatmap.values.data();
  for (int t = 0; t < T; ++t) values[image.slot_pixel(t)] = slot_prob[t] * (1.0f / image.slot_count(t));
  const auto& touched = image.touched();  // ascending
  heatmap.support.assign(touched.begin(), touched.end());
}

}  // namespace

void Model::heatmap(const RasterCells& cells, Workspace& ws) const {
  if (!ws.scratch || ws.scratch->key != workspace_key(cfg_) || !ws.scratch->ranked)
    throw InputError("model heatmap: the workspace holds no rank() of this model");
  const Impl& m = *impl_;
  Workspace::Scratch& s = *ws.scratch;
  s.ranked = false;  // one heatmap per rank: a second call would mix in stale rows
  const int Rc = cfg_.raster_channels, h = cfg_.raster_rows(), w = cfg_.raster_cols();
  const int k = static_cast<int>(ws.top_lanes.size());
  ws.heatmap.reset(m.geometry);
  if (k == 0) return;
  const int n = k * h * w;
  if (cells.num_lanes != k || cells.geom.rows() < n || static_cast<int>(cells.pixel.size()) < n)
    throw InputError("model heatmap: raster cells of " + std::to_string(cells.num_lanes) +
                     " lanes (" + std::to_string(cells.pixel.size()) + " cells) for " +
                     std::to_string(k) + " top lanes of " + std::to_string(h * w) + " cells each");

  // 10. raster features from the top lanes' encodings
  auto top_enc = s.top_enc.topRows(k);
  for (int i = 0; i < k; ++i) top_enc.row(i) = ws.graph2.row(ws.top_lanes[i]);
  auto rlong = s.raster_long.topRows(k);
  auto rlat = s.raster_lat.topRows(k);
  m.raster_long.apply(top_enc, rlong);
  m.raster_lat.apply(top_enc, rlat);
  // The cell-head kernel reads each cell's inputs where they lie; the layer path assembles cell_in.
  const bool layers = m.cell_head.empty();
  if (Rc == 8)
    layers ? raster_features<8, true>(s.raster_long, s.raster_lat, k, h, w, Rc, ws.cell_feats, s.cell_in)
           : raster_features<8, false>(s.raster_long, s.raster_lat, k, h, w, Rc, ws.cell_feats, s.cell_in);
  else
    layers ? raster_features<0, true>(s.raster_long, s.raster_lat, k, h, w, Rc, ws.cell_feats, s.cell_in)
           : raster_features<0, false>(s.raster_long, s.raster_lat, k, h, w, Rc, ws.cell_feats, s.cell_in);

  // 11. image connection
  const int32_t* pixel = cells.pixel.data();
  image_connection(pixel, n, m.geometry.rows * m.geometry.cols, Rc, m.image_proj, ws.cell_feats, s,
                   /*gather=*/layers);

  // 12. cell head on [Rf, I2 at the cell's pixel, cell_geom]
  if (layers) {
    auto cell_in = s.cell_in.topRows(n);
    cell_in.rightCols(kCellGeomDim) = cells.geom.topRows(n);
    auto hidden = s.cell_hidden.topRows(n);
    m.cell_hidden.apply(cell_in, hidden, /*relu=*/true);
    auto prob = ws.cell_prob.topRows(n);
    m.cell_out.apply(hidden, prob);
    nn::sigmoid(prob);
  } else {
    // The head's input and hidden rows never leave the registers.
    const kernels::CellHeadArgs args{ws.cell_feats.data(), Rc, cells.geom.data(), cells.geom.cols(),
                                     s.cell_slot.data(), s.image.slot_data(0), Rc, m.cell_head.data(),
                                     m.cell_head.hidden_padded(), m.cell_head.b_out(), ws.cell_prob.data(),
                                     n, Rc, kCellGeomDim};
    kernels::cell_head(m.cell_head, args);
  }

  // 13. heatmap
  mean_per_slot(s.cell_slot.data(), n, ws.cell_prob, s.image, s.slot_prob, ws.heatmap);
}

void Model::complete(const Features& f, const std::vector<EndPoint>& ends, int n,
                     std::vector<Eigen::MatrixX2d>& out) const {
  const int Th = cfg_.hist_steps, T = cfg_.future_steps;
  if (n < 0 || n > static_cast<int>(ends.size()))
    throw InputError("model complete: n = " + std::to_string(n) + " but " +
                     std::to_string(ends.size()) + " end points given");
  if (f.target_hist.size() != kTargetStepDim * Th)
    throw InputError("model complete: target_hist has " + std::to_string(f.target_hist.size()) +
                     " values, expected hist_steps*3 = " + std::to_string(kTargetStepDim * Th));
  const auto& mlp = impl_->traj_mlp;
  const double s = cfg_.feature_scale;
  if (static_cast<int>(out.size()) != n) out.resize(n);
  StackVector x(kTargetStepDim * Th + 2), h1(cfg_.mlp_hidden), h2(cfg_.mlp_hidden), y(2 * T);
  x.head(kTargetStepDim * Th) = f.target_hist;
  for (int e = 0; e < n; ++e) {
    x(kTargetStepDim * Th) = static_cast<float>(ends[e].x * s);
    x(kTargetStepDim * Th + 1) = static_cast<float>(ends[e].y * s);
    h1.noalias() = mlp[0].weight * x;
    h1 = (h1 + mlp[0].bias.transpose()).cwiseMax(0.0f);
    h2.noalias() = mlp[1].weight * h1;
    h2 = (h2 + mlp[1].bias.transpose()).cwiseMax(0.0f);
    y.noalias() = mlp[2].weight * h2;
    y += mlp[2].bias.transpose();
    Eigen::MatrixX2d& traj = out[e];
    if (traj.rows() != T) traj.resize(T, 2);
    for (int t = 0; t < T; ++t) {
      traj(t, 0) = y(2 * t) / s;
      traj(t, 1) = y(2 * t + 1) / s;
    }
    traj(T - 1, 0) = ends[e].x;  // the trajectory ends where the sampler says
    traj(T - 1, 1) = ends[e].y;
  }
}

}  // namespace gohome
