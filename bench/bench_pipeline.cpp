// Per-stage timings of the prediction pipeline on synthetic grid scenes, one thread.
//
//   bench_pipeline [--weights FILE] [--reps N] [--seed S] [--sizes LIST] [--scene-threads LIST]
//
// Without --weights the model has random weights (timings do not depend on the values).
// Stages per target, in the Predictor's order: featurize, Model::rank (encoders, graph, lane
// ranking), the raster cell geometry of the top-k lanes (Featurizer::raster_cells),
// Model::heatmap (rasters, image connection, cell head), sampler, completion, and the whole
// Predictor::predict call for one target. Map pre-processing (LaneGraph::build, and for a
// lane_frame "lane" model Model::encode_pieces, which rank() then reads) is timed per scene.
// Then the whole scene: every vehicle target predicted, split over 1, 2, ... Predictors running
// in parallel threads as the nodelet's ~threads pool does (one Predictor per thread).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gohome/errors.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/lane_graph.hpp"
#include "gohome/model.hpp"
#include "gohome/predictor.hpp"
#include "gohome/sampler.hpp"
#include "gohome/sim/synthetic.hpp"
#include "gohome/weights.hpp"

#include "cli.hpp"
#include "gohome/kernels/gemm.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace gohome;

double micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

struct Samples {
  std::vector<double> us;
  double quantile(double q) {
    std::sort(us.begin(), us.end());
    if (us.empty()) return 0;
    const double pos = q * (us.size() - 1);
    const size_t lo = static_cast<size_t>(pos);
    const size_t hi = std::min(lo + 1, us.size() - 1);
    return us[lo] + (pos - lo) * (us[hi] - us[lo]);
  }
};

struct SceneSize {
  std::string name;
  int blocks_x, blocks_y, agents;
};

void usage() {
  std::printf(
      "bench_pipeline: per-stage timings of the GOHOME pipeline on synthetic grid scenes (1 thread)\n"
      "  --weights FILE   safetensors weights (default: random weights of the default config)\n"
      "  --reps N         repetitions over all targets of a scene (default 20)\n"
      "  --seed S         scene and weight seed (default 1)\n"
      "  --sizes LIST     comma-separated BXxBY:AGENTS grids (default 2x1:10,3x3:40,6x6:64;\n"
      "                   2x1 gives ~170 lanelet pieces, near the paper's ~140)\n"
      "  --scene-threads LIST  comma-separated thread counts for the whole-scene rows (default 1,2)\n"
      "  --help\n");
}

std::vector<SceneSize> parse_sizes(const std::string& s) {
  std::vector<SceneSize> out;
  size_t start = 0;
  while (start < s.size()) {
    const size_t end = std::min(s.find(',', start), s.size());
    const std::string item = s.substr(start, end - start);
    int bx = 0, by = 0, n = 0;
    if (std::sscanf(item.c_str(), "%dx%d:%d", &bx, &by, &n) != 3 || bx < 1 || by < 1 || n < 1)
      throw InputError("--sizes: bad item '" + item + "' (expected BXxBY:AGENTS, e.g. 2x2:10)");
    out.push_back({item, bx, by, n});
    start = end + 1;
  }
  return out;
}

std::vector<int> parse_threads(const std::string& s) {
  std::vector<int> out;
  size_t start = 0;
  while (start < s.size()) {
    const size_t end = std::min(s.find(',', start), s.size());
    const std::string item = s.substr(start, end - start);
    int n = 0;
    char extra = 0;
    if (std::sscanf(item.c_str(), "%d%c", &n, &extra) != 1 || n < 1 || n > 256)
      throw InputError("--scene-threads: bad item '" + item + "' (expected thread counts 1..256, e.g. 1,2)");
    out.push_back(n);
    start = end + 1;
  }
  return out;
}

}  // namespace

// The CPU's model name and SIMD flags, so that every printed figure says where it came from.
static std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, model = "unknown", flags;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(0, line.find_last_not_of(" \t", colon - 1) + 1);
    const std::string value = line.substr(std::min(line.size(), colon + 2));
    if (key == "model name" && model == "unknown") model = value;
    if (key == "flags" && flags.empty()) flags = " " + value + " ";
  }
  std::string simd;
  for (const char* f : {"sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512bw", "avx512vl"})
    if (flags.find(std::string(" ") + f + " ") != std::string::npos) simd += std::string(simd.empty() ? "" : " ") + f;
  return model + " [" + (simd.empty() ? "no SIMD flags found" : simd) + "]";
}

namespace {

struct BenchArgs {
  std::string weights_path;
  int reps = 20;
  unsigned seed = 1;
  std::string sizes = "2x1:10,3x3:40,6x6:64";
  std::string threads = "1,2";
};

// false: --help was given (usage printed).
bool parse_args(int argc, char** argv, BenchArgs& a) {
  cli::Args args("bench_pipeline", argc, argv);
  while (args.next()) {
    if (args.help()) {
      usage();
      return false;
    } else if (args.flag() == "--weights") {
      a.weights_path = args.value();
    } else if (args.flag() == "--reps") {
      a.reps = static_cast<int>(args.integer(1, 1000000));
    } else if (args.flag() == "--seed") {
      a.seed = static_cast<unsigned>(args.integer(0, 4294967295LL));
    } else if (args.flag() == "--sizes") {
      a.sizes = args.value();
    } else if (args.flag() == "--scene-threads") {
      a.threads = args.value();
    } else {
      args.unknown();
    }
  }
  return true;
}

void print_row(const char* name, Samples& s) {
  std::printf("  %-34s %8zu %10.1f %12.1f %12.1f\n", name, s.us.size(), s.quantile(0.0),
              s.quantile(0.5), s.quantile(0.9));
}

// Each stage of one target's prediction, timed on its own, then the whole Predictor::predict
// call for that target; every vehicle target of the scene, reps times after one untimed
// warm-up pass that sizes every buffer. Prints the scene's line and the stage table.
void time_stages(const Scene& scene, const std::vector<size_t>& targets, const Model& model,
                 Predictor& predictor, int reps, const SceneSize& size) {
  const ModelConfig& cfg = model.config();
  const Featurizer featurizer(cfg);
  GreedySampler sampler(cfg.sampler_radius, cfg.sampler_mean_shift_steps);
  const double t_now = scene.current_time;
  Samples build, feat, rank, raster, heat, fwd, samp, comp, pred;
  LaneGraph graph;
  for (int r = 0; r < std::max(1, reps / 4); ++r) {
    const auto t0 = Clock::now();
    graph = LaneGraph::build(scene.lanelets, cfg);
    build.us.push_back(micros(t0, Clock::now()));
  }
  // lane_frame "lane": the lane encoder runs once per map, as in Predictor::set_map.
  Samples encode;
  RowMatrixXf pieces;
  if (model.encodes_lanes_per_map())
    for (int r = 0; r < std::max(1, reps / 4); ++r) {
      const auto t0 = Clock::now();
      model.encode_pieces(graph, pieces);
      encode.us.push_back(micros(t0, Clock::now()));
    }
  const RowMatrixXf* per_map = model.encodes_lanes_per_map() ? &pieces : nullptr;
  Features f;
  Workspace ws;
  RasterCells cells;
  std::vector<EndPoint> ends;
  std::vector<Eigen::MatrixX2d> trajs;
  double lanes_sum = 0, support_sum = 0, fallbacks = 0;
  int counted = 0;
  for (int r = -1; r < reps; ++r)
    for (size_t j : targets) {
      const auto t0 = Clock::now();
      featurizer.featurize(graph, scene.agents, j, t_now, f);
      const auto t1 = Clock::now();
      if (f.num_lanes == 0) continue;
      model.rank(f, ws, per_map);
      const auto t2a = Clock::now();
      featurizer.raster_cells(graph, f, ws.top_lanes.data(), static_cast<int>(ws.top_lanes.size()), cells);
      const auto t2b = Clock::now();
      model.heatmap(cells, ws);
      const auto t2 = Clock::now();
      const int n = sampler.sample(ws.heatmap, cfg.num_modes, ends);
      const auto t3 = Clock::now();
      if (n > 0) model.complete(f, ends, n, trajs);
      const auto t4 = Clock::now();
      const auto p = predictor.predict(scene.agents, t_now, {scene.agents[j].id});
      const auto t5 = Clock::now();
      if (r < 0) continue;
      feat.us.push_back(micros(t0, t1));
      rank.us.push_back(micros(t1, t2a));
      raster.us.push_back(micros(t2a, t2b));
      heat.us.push_back(micros(t2b, t2));
      fwd.us.push_back(micros(t1, t2));
      samp.us.push_back(micros(t2, t3));
      comp.us.push_back(micros(t3, t4));
      pred.us.push_back(micros(t4, t5));
      lanes_sum += f.num_lanes;
      support_sum += ws.heatmap.support.size();
      fallbacks += p[0].fallback ? 1 : 0;
      ++counted;
    }
  const double denom = std::max(1, counted);
  std::printf("\nscene %s: grid %dx%d, %zu lanelets -> %zu pieces, %zu agents, %zu vehicle targets, "
              "t=%.1f s; mean %.1f lanes encoded, %.0f heatmap pixels in support, %.0f%% fallback\n",
              size.name.c_str(), size.blocks_x, size.blocks_y, scene.lanelets.size(),
              graph.pieces().size(), scene.agents.size(), targets.size(), t_now, lanes_sum / denom,
              support_sum / denom, 100.0 * fallbacks / denom);
  // min: the best case on a shared machine (least preemption); median and p90 include it.
  std::printf("  %-34s %8s %10s %12s %12s\n", "stage", "n", "min [us]", "median [us]", "p90 [us]");
  print_row("map: LaneGraph::build (per map)", build);
  if (per_map != nullptr) print_row("map: Model::encode_pieces (per map)", encode);
  print_row("featurize", feat);
  print_row("model forward (rank+cells+heatmap)", fwd);
  print_row("  Model::rank (enc+graph+ranking)", rank);
  print_row("  raster cell geometry (top-k)", raster);
  print_row("  Model::heatmap (rasters+cells)", heat);
  print_row("sampler", samp);
  print_row("completion (traj MLP)", comp);
  print_row("Predictor::predict (1 target)", pred);
}

// The whole scene, every vehicle target, split in contiguous slices over `threads` Predictors of
// the pool, as the nodelet's ~threads does. Prints one row.
void time_whole_scene(const Scene& scene, const std::vector<int64_t>& ids,
                      std::vector<std::unique_ptr<Predictor>>& pool, int threads, int reps) {
  const double t_now = scene.current_time;
  std::vector<std::vector<int64_t>> slices(threads);
  for (size_t i = 0; i < ids.size(); ++i) slices[i * threads / ids.size()].push_back(ids[i]);
  Samples whole;
  for (int r = -1; r < reps; ++r) {
    const auto t0 = Clock::now();
    std::vector<std::future<size_t>> others;
    for (int k = 1; k < threads; ++k)
      others.push_back(std::async(std::launch::async, [&, k] {
        return pool[k]->predict(scene.agents, t_now, slices[k]).size();
      }));
    size_t n = pool[0]->predict(scene.agents, t_now, slices[0]).size();
    for (auto& f : others) n += f.get();
    const auto t1 = Clock::now();
    if (n != ids.size()) throw Error("whole scene: " + std::to_string(n) + " predictions for " +
                                     std::to_string(ids.size()) + " targets");
    if (r >= 0) whole.us.push_back(micros(t0, t1));
  }
  char name[64];
  std::snprintf(name, sizeof name, "whole scene, %zu targets, %d thr", ids.size(), threads);
  print_row(name, whole);
}

void run(BenchArgs a) {
  Eigen::setNbThreads(1);
  const auto sizes = parse_sizes(a.sizes);
  const auto scene_threads = parse_threads(a.threads);
  std::string temp_file;
  if (a.weights_path.empty()) {
    a.weights_path = temp_file = cli::write_random_weights("gohome_bench", a.seed);
    std::printf("weights: RANDOM (default config, seed %u)\n", a.seed);
  } else {
    std::printf("weights: %s\n", a.weights_path.c_str());
  }
  const WeightsFile file = WeightsFile::load(a.weights_path);
  const Model model(file);
  const ModelConfig& cfg = model.config();
  Predictor predictor({a.weights_path});
  std::vector<std::unique_ptr<Predictor>> pool;  // the whole-scene rows' threads
  for (int i = 0; i < *std::max_element(scene_threads.begin(), scene_threads.end()); ++i)
    pool.push_back(std::make_unique<Predictor>(std::vector<std::string>{a.weights_path}));
  if (!temp_file.empty()) std::filesystem::remove(temp_file);
  std::printf("cpu: %s; core built for %s; product kernel: %s (GOHOME_KERNEL forces generic, avx2 or avx512)\n",
              cpu_model().c_str(), kernels::build_level(), kernels::isa_name(kernels::active_isa()));
  std::printf("config: C=%d, top_k=%d, heatmap %dx%d @ %.2f m, max_lanes=%d, K=%d; reps=%d, 1 thread\n",
              cfg.channels, cfg.top_k, cfg.heatmap_rows, cfg.heatmap_cols, cfg.heatmap_resolution,
              cfg.max_lanes, cfg.num_modes, a.reps);
  const Featurizer featurizer(cfg);
  for (const SceneSize& size : sizes) {
    synthetic::Options opt;
    opt.seed = a.seed;
    opt.num_agents = size.agents;
    const Scene scene = synthetic::generate_grid(size.blocks_x, size.blocks_y, opt);
    predictor.set_map(scene.lanelets);
    std::vector<size_t> targets;
    std::vector<int64_t> ids;
    for (size_t j = 0; j < scene.agents.size(); ++j) {
      AgentState s;
      if (scene.agents[j].cls == AgentClass::Vehicle &&
          featurizer.state_at(scene.agents[j], scene.current_time, s)) {
        targets.push_back(j);
        ids.push_back(scene.agents[j].id);
      }
    }
    time_stages(scene, targets, model, predictor, a.reps, size);
    for (auto& p : pool) p->set_map(scene.lanelets);
    for (int threads : scene_threads) time_whole_scene(scene, ids, pool, threads, a.reps);
  }
}

}  // namespace

int main(int argc, char** argv) {
  BenchArgs args;
  if (!parse_args(argc, argv, args)) return 0;
  return cli::run_main("bench_pipeline", [&] { run(args); });
}
