// Generates a synthetic scene, predicts every vehicle at t_now and scores the K modes against
// the generated future (ADE/FDE). No ROS.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "gohome/errors.hpp"
#include "gohome/fallback.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/model.hpp"
#include "gohome/predictor.hpp"
#include "gohome/sim/synthetic.hpp"
#include "gohome/weights.hpp"

#include "cli.hpp"

namespace {

using namespace gohome;

void usage() {
  std::printf(
      "gohome_predict_demo: predict every vehicle of a synthetic scene and score it\n"
      "  --weights FILE    safetensors weights (default: RANDOM weights, meaningless predictions)\n"
      "  --layout NAME     straight|curve|intersection4|intersection_t|merge|roundabout\n"
      "                    (as gohome::synthetic::to_string spells them; default intersection4)\n"
      "  --seed N          scene seed (default 0)\n"
      "  --agents N        number of vehicles (default 8)\n"
      "  --t SECONDS       prediction time t_now (default 3.0)\n"
      "  --help\n"
      "Prints, per vehicle, the K end points and probabilities and, per mode, ADE/FDE (m) against\n"
      "the generated future; then the mean minADE/minFDE and those of the constant-velocity mode.\n");
}

struct Errors {
  double ade = std::numeric_limits<double>::quiet_NaN(), fde = ade;
};

// Displacement errors of a (T, 2) world-frame trajectory against the future of `truth`; steps
// without a ground-truth state are skipped, FDE is at the last step that has one.
Errors score(const Featurizer& f, const Agent& truth, double t_now, double dt,
             const Eigen::MatrixX2d& points) {
  Errors e;
  double sum = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    AgentState s;
    if (!f.state_at(truth, t_now + (i + 1) * dt, s)) continue;
    const double d = std::hypot(points(i, 0) - s.x, points(i, 1) - s.y);
    sum += d;
    ++n;
    e.fde = d;
  }
  if (n > 0) e.ade = sum / n;
  return e;
}

struct DemoArgs {
  std::string weights_path, layout = "intersection4";
  uint64_t seed = 0;
  int num_agents = 8;
  double t_now = 3.0;
};

// false: --help was given (usage printed).
bool parse_args(int argc, char** argv, DemoArgs& a) {
  cli::Args args("gohome_predict_demo", argc, argv);
  while (args.next()) {
    if (args.help()) {
      usage();
      return false;
    } else if (args.flag() == "--weights") {
      a.weights_path = args.value();
    } else if (args.flag() == "--layout") {
      a.layout = args.value();
    } else if (args.flag() == "--seed") {
      a.seed = static_cast<uint64_t>(args.integer(0, std::numeric_limits<long long>::max()));
    } else if (args.flag() == "--agents") {
      a.num_agents = static_cast<int>(args.integer(1, 10000));
    } else if (args.flag() == "--t") {
      a.t_now = args.number();
    } else {
      args.unknown();
    }
  }
  return true;
}

// What the predictor may see: the tracks cut at t_now.
std::vector<Agent> observed_past(const Scene& scene, double t_now) {
  std::vector<Agent> observed = scene.agents;
  for (Agent& a : observed)
    a.history.erase(std::remove_if(a.history.begin(), a.history.end(),
                                   [&](const AgentState& s) { return s.t > t_now + 1e-9; }),
                    a.history.end());
  return observed;
}

struct Totals {
  double min_ade = 0, min_fde = 0, cv_ade = 0, cv_fde = 0;
  int scored = 0;
};

// Prints one prediction's modes with their errors against the generated future, and adds its
// minADE/minFDE and those of constant velocity to the totals.
void report(const Featurizer& featurizer, const Agent& truth, const Prediction& p, double t_now,
            const ModelConfig& cfg, Totals& totals) {
  std::printf("\nagent %lld: %s%s\n", static_cast<long long>(p.agent_id),
              p.fallback ? "FALLBACK: " : "network", p.fallback ? p.fallback_reason.c_str() : "");
  double min_ade = std::numeric_limits<double>::infinity(), min_fde = min_ade;
  for (size_t m = 0; m < p.modes.size(); ++m) {
    const Trajectory& t = p.modes[m];
    const Errors e = score(featurizer, truth, t_now, cfg.dt, t.points);
    std::printf("  mode %zu  p=%.3f  end (%8.2f, %8.2f)  ADE %6.2f  FDE %6.2f\n", m, t.probability,
                t.points(t.points.rows() - 1, 0), t.points(t.points.rows() - 1, 1), e.ade, e.fde);
    if (std::isfinite(e.ade)) {
      min_ade = std::min(min_ade, e.ade);
      min_fde = std::min(min_fde, e.fde);
    }
  }
  AgentState now;
  featurizer.state_at(truth, t_now, now);
  const auto cv = physics_fallback(now, 1, cfg.future_steps, cfg.dt);
  const Errors cve = score(featurizer, truth, t_now, cfg.dt, cv[0].points);
  if (!std::isfinite(min_ade) || !std::isfinite(cve.ade)) {
    std::printf("  no ground-truth future\n");
    return;
  }
  std::printf("  minADE %.2f  minFDE %.2f   (constant velocity: ADE %.2f  FDE %.2f)\n", min_ade,
              min_fde, cve.ade, cve.fde);
  totals.min_ade += min_ade;
  totals.min_fde += min_fde;
  totals.cv_ade += cve.ade;
  totals.cv_fde += cve.fde;
  ++totals.scored;
}

int run(DemoArgs a) {
  synthetic::Options opt;
  opt.layout = synthetic::layout_from_string(a.layout);
  opt.seed = a.seed;
  opt.num_agents = a.num_agents;
  opt.current_time = a.t_now;
  const Scene scene = synthetic::generate(opt);

  std::string temp_file;
  const bool random = a.weights_path.empty();
  if (random) {
    a.weights_path = temp_file = cli::write_random_weights("gohome_demo", 1);
    std::fprintf(stderr, "WARNING: RANDOM WEIGHTS (no --weights given): the predictions are meaningless\n");
    std::printf("*** RANDOM WEIGHTS: predictions are meaningless; pass --weights FILE ***\n");
  }
  Predictor predictor({a.weights_path});
  if (!temp_file.empty()) std::filesystem::remove(temp_file);
  const ModelConfig& cfg = predictor.config();
  const auto warnings = predictor.set_map(scene.lanelets);
  for (const auto& w : warnings) std::printf("map warning: %s\n", w.c_str());

  const std::vector<Agent> observed = observed_past(scene, a.t_now);
  const Featurizer featurizer(cfg);
  std::vector<int64_t> ids;
  for (const Agent& agent : observed) {
    AgentState s;
    if (agent.cls == AgentClass::Vehicle && featurizer.state_at(agent, a.t_now, s)) ids.push_back(agent.id);
  }
  std::printf("scene: layout %s, seed %llu, %zu lanelets -> %zu pieces, %zu agents, %zu vehicles "
              "predicted at t=%.2f s, K=%d, horizon %.1f s\n",
              synthetic::to_string(opt.layout), static_cast<unsigned long long>(a.seed),
              scene.lanelets.size(), predictor.graph().pieces().size(), scene.agents.size(), ids.size(),
              a.t_now, cfg.num_modes, cfg.future_steps * cfg.dt);
  Totals totals;
  for (const Prediction& p : predictor.predict(observed, a.t_now, ids)) {
    const auto truth = std::find_if(scene.agents.begin(), scene.agents.end(),
                                    [&](const Agent& agent) { return agent.id == p.agent_id; });
    report(featurizer, *truth, p, a.t_now, cfg, totals);
  }
  const int n = totals.scored;
  if (n > 0)
    std::printf("\nmean over %d vehicles: minADE_%d %.2f m, minFDE_%d %.2f m; constant velocity ADE %.2f m, "
                "FDE %.2f m%s\n",
                n, cfg.num_modes, totals.min_ade / n, cfg.num_modes, totals.min_fde / n,
                totals.cv_ade / n, totals.cv_fde / n, random ? "  [RANDOM WEIGHTS]" : "");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  DemoArgs args;
  if (!parse_args(argc, argv, args)) return 0;
  return cli::run_main("gohome_predict_demo", [&] { return run(args); });
}
