// Cost of one target's prediction as the scene and the model grow, one thread.
//
//   bench_scaling [--reps N] [--seed S] [--csv FILE] [--sweeps LIST]
//
// Four sweeps, each varying one thing from the default config on synthetic grid scenes (random
// weights of each config; timings do not depend on the values):
//   lanes   lanes in range: the encoded square (input_range 48..256 m) on a 6x6 grid, max_lanes 1024
//   agents  agents in the scene (2..400) on a 3x3 grid, max_agents 256; the generator fits about
//           170 moving vehicles there, about 54 of them inside one target's encoded square
//   topk    top_k 5..40 on the paper-size 2x1 grid, 10 agents
//   range   heatmap side 192..384 m at 0.5 m (384..768 pixels) on the 2x1 grid
// Each point gives the median and p90 of Predictor::predict for one target over every vehicle
// target and --reps passes, the mean lanes and agents encoded, and the process's resident memory
// after the point (VmRSS; the allocator keeps freed pages, so later points read high). A first
// point of the default config gives the resident memory of one Predictor.
// docs/benchmarks.md has a run; bench/plot_scaling.py draws the CSV.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <unistd.h>
#include <vector>

#include <Eigen/Core>

#include "gohome/errors.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/model.hpp"
#include "gohome/predictor.hpp"
#include "gohome/sim/synthetic.hpp"
#include "gohome/weights.hpp"

#include "cli.hpp"
#include "gohome/kernels/gemm.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace gohome;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(pos), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

double rss_mib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

struct Point {
  std::string sweep;
  double value;        // the swept quantity
  double lanes = 0, agents = 0;
  size_t n = 0;
  double median_us = 0, p90_us = 0, rss = 0;
};

Point measure(const std::string& sweep, double value, const ModelConfig& cfg, int bx, int by,
              int agents, unsigned seed, int reps) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("gohome_scaling_" + std::to_string(::getpid()) + ".safetensors")).string();
  WeightsFile::save(path, cfg, Model::random_tensors(cfg, seed));
  Predictor predictor({path});
  std::filesystem::remove(path);
  synthetic::Options opt;
  opt.seed = seed;
  opt.num_agents = agents;
  const Scene scene = synthetic::generate_grid(bx, by, opt);
  predictor.set_map(scene.lanelets);
  const Featurizer featurizer(cfg);
  const double t_now = scene.current_time;
  std::vector<int64_t> ids;
  for (const Agent& a : scene.agents) {
    AgentState s;
    if (a.cls == AgentClass::Vehicle && featurizer.state_at(a, t_now, s)) ids.push_back(a.id);
  }
  Point p{sweep, value};
  Features f;
  for (const Agent& a : scene.agents) {
    const auto it = std::find(ids.begin(), ids.end(), a.id);
    if (it == ids.end()) continue;
    featurizer.featurize(predictor.graph(), scene.agents, static_cast<size_t>(&a - scene.agents.data()), t_now, f);
    p.lanes += f.num_lanes;
    p.agents += f.num_agents;
  }
  p.lanes /= std::max<size_t>(1, ids.size());
  p.agents /= std::max<size_t>(1, ids.size());
  std::vector<double> us;
  for (int r = -1; r < reps; ++r)  // one untimed pass sizes every buffer
    for (int64_t id : ids) {
      const auto t0 = Clock::now();
      const auto out = predictor.predict(scene.agents, t_now, {id});
      const auto t1 = Clock::now();
      if (out.size() != 1) throw Error("no prediction for target " + std::to_string(id));
      if (r >= 0) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
  p.n = us.size();
  p.median_us = quantile(us, 0.5);
  p.p90_us = quantile(us, 0.9);
  p.rss = rss_mib();
  return p;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t end = std::min(s.find(',', start), s.size());
    if (end > start) out.push_back(s.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

void usage() {
  std::printf(
      "bench_scaling: cost per target against lanes in range, agents, top-k and heatmap range (1 thread)\n"
      "  --reps N        passes over the targets of each point (default 5)\n"
      "  --seed S        scene and weight seed (default 1)\n"
      "  --sweeps LIST   comma-separated subset of lanes,agents,topk,range (default all)\n"
      "  --csv FILE      also write the points as CSV (bench/plot_scaling.py draws it)\n"
      "  --help\n");
}

struct ScalingArgs {
  int reps = 5;
  unsigned seed = 1;
  std::string csv_path, sweeps = "lanes,agents,topk,range";
};

// false: --help was given (usage printed).
bool parse_args(int argc, char** argv, ScalingArgs& a) {
  cli::Args args("bench_scaling", argc, argv);
  while (args.next()) {
    if (args.help()) {
      usage();
      return false;
    } else if (args.flag() == "--reps") {
      a.reps = static_cast<int>(args.integer(1, 1000000));
    } else if (args.flag() == "--seed") {
      a.seed = static_cast<unsigned>(args.integer(0, 4294967295LL));
    } else if (args.flag() == "--sweeps") {
      a.sweeps = args.value();
    } else if (args.flag() == "--csv") {
      a.csv_path = args.value();
    } else {
      args.unknown();
    }
  }
  return true;
}

// The points of one sweep, each printed as it is measured.
void run_sweep(const std::string& s, const ScalingArgs& a, std::vector<Point>& points) {
  auto run = [&](const Point& p) {
    std::printf("%-7s %8.0f  lanes %6.1f  agents %5.1f  n %5zu  median %9.1f us  p90 %9.1f us  RSS %7.1f MiB\n",
                p.sweep.c_str(), p.value, p.lanes, p.agents, p.n, p.median_us, p.p90_us, p.rss);
    std::fflush(stdout);
    points.push_back(p);
  };
  if (s == "lanes") {
    for (double range : {48.0, 64.0, 96.0, 128.0, 160.0, 192.0, 256.0}) {
      ModelConfig cfg;
      cfg.input_range = range;
      cfg.max_lanes = 1024;
      run(measure(s, range, cfg, 6, 6, 40, a.seed, a.reps));
    }
  } else if (s == "agents") {
    for (int n : {2, 10, 50, 100, 200, 400}) {
      ModelConfig cfg;
      cfg.max_agents = 256;
      run(measure(s, n, cfg, 3, 3, n, a.seed, a.reps));
    }
  } else if (s == "topk") {
    for (int k : {5, 10, 20, 30, 40}) {
      ModelConfig cfg;
      cfg.top_k = k;
      run(measure(s, k, cfg, 2, 1, 10, a.seed, a.reps));
    }
  } else {
    for (double side : {192.0, 256.0, 320.0, 384.0}) {
      ModelConfig cfg;
      cfg.heatmap_rows = cfg.heatmap_cols = static_cast<int>(side / cfg.heatmap_resolution);
      cfg.heatmap_origin_x = cfg.heatmap_origin_y = -side / 2;
      run(measure(s, side, cfg, 2, 1, 10, a.seed, a.reps));
    }
  }
}

void write_csv(const std::string& path, const std::vector<Point>& points) {
  std::ofstream out(path);
  if (!out) throw InputError("--csv: cannot write " + path);
  out << "sweep,value,lanes,agents,n,median_us,p90_us,rss_mib\n";
  for (const auto& p : points)
    out << p.sweep << ',' << p.value << ',' << p.lanes << ',' << p.agents << ',' << p.n << ','
        << p.median_us << ',' << p.p90_us << ',' << p.rss << '\n';
}

void run(const ScalingArgs& a) {
  Eigen::setNbThreads(1);
  const auto sweeps = split(a.sweeps);
  for (const auto& s : sweeps)
    if (s != "lanes" && s != "agents" && s != "topk" && s != "range")
      throw InputError("--sweeps: unknown sweep '" + s + "' (lanes, agents, topk, range)");
  std::printf("core built for %s; product kernel: %s; reps=%d, 1 thread; start RSS %.1f MiB\n",
              kernels::build_level(), kernels::isa_name(kernels::active_isa()), a.reps, rss_mib());
  // First, in a fresh process: what one Predictor of the default config holds, with the
  // paper-size map set and every buffer sized by its predictions (scene and weights file
  // included, which are small beside the workspace).
  const double rss_start = rss_mib();
  const Point base = measure("default", 0, ModelConfig{}, 2, 1, 10, a.seed, a.reps);
  std::printf("default config, 2x1:10: median %.1f us; resident memory %.1f MiB with the Predictor "
              "(+%.1f MiB over the process before it)\n", base.median_us, base.rss, base.rss - rss_start);
  std::vector<Point> points{base};
  for (const auto& s : sweeps) run_sweep(s, a, points);
  if (!a.csv_path.empty()) write_csv(a.csv_path, points);
}

}  // namespace

int main(int argc, char** argv) {
  ScalingArgs args;
  if (!parse_args(argc, argv, args)) return 0;
  return cli::run_main("bench_scaling", [&] { run(args); });
}
