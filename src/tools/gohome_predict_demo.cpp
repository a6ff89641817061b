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

}  // namespace

int main(int argc, char** argv) {
  std::string weights_path, layout = "intersection4";
  uint64_t seed = 0;
  int num_agents = 8;
  double t_now = 3.0;
  cli::Args args("gohome_predict_demo", argc, argv);
  while (args.next()) {
    if (args.help()) {
      usage();
      return 0;
    } else if (args.flag() == "--weights") {
      weights_path = args.value();
    } else if (args.flag() == "--layout") {
      layout = args.value();
    } else if (args.flag() == "--seed") {
      seed = static_cast<uint64_t>(args.integer(0, std::numeric_limits<long long>::max()));
    } else if (args.flag() == "--agents") {
      num_agents = static_cast<int>(args.integer(1, 10000));
    } else if (args.flag() == "--t") {
      t_now = args.number();
    } else {
      args.unknown();
    }
  }
  try {
    synthetic::Options opt;
    opt.layout = synthetic::layout_from_string(layout);
    opt.seed = seed;
    opt.num_agents = num_agents;
    opt.current_time = t_now;
    const Scene scene = synthetic::generate(opt);

    std::string temp_file;
    const bool random = weights_path.empty();
    if (random) {
      weights_path = temp_file = cli::write_random_weights("gohome_demo", 1);
      std::fprintf(stderr, "WARNING: RANDOM WEIGHTS (no --weights given): the predictions are meaningless\n");
      std::printf("*** RANDOM WEIGHTS: predictions are meaningless; pass --weights FILE ***\n");
    }
    Predictor predictor({weights_path});
    if (!temp_file.empty()) std::filesystem::remove(temp_file);
    const ModelConfig& cfg = predictor.config();
    const auto warnings = predictor.set_map(scene.lanelets);
    for (const auto& w : warnings) std::printf("map warning: %s\n", w.c_str());

    // The predictor sees only the past: tracks cut at t_now.
    std::vector<Agent> observed = scene.agents;
    for (Agent& a : observed)
      a.history.erase(std::remove_if(a.history.begin(), a.history.end(),
                                     [&](const AgentState& s) { return s.t > t_now + 1e-9; }),
                      a.history.end());
    const Featurizer featurizer(cfg);
    std::vector<int64_t> ids;
    for (const Agent& a : observed) {
      AgentState s;
      if (a.cls == AgentClass::Vehicle && featurizer.state_at(a, t_now, s)) ids.push_back(a.id);
    }
    std::printf("scene: layout %s, seed %llu, %zu lanelets -> %zu pieces, %zu agents, %zu vehicles "
                "predicted at t=%.2f s, K=%d, horizon %.1f s\n",
                synthetic::to_string(opt.layout), static_cast<unsigned long long>(seed),
                scene.lanelets.size(), predictor.graph().pieces().size(), scene.agents.size(), ids.size(),
                t_now, cfg.num_modes, cfg.future_steps * cfg.dt);
    const auto preds = predictor.predict(observed, t_now, ids);

    double min_ade_sum = 0, min_fde_sum = 0, cv_ade_sum = 0, cv_fde_sum = 0;
    int scored = 0;
    for (const Prediction& p : preds) {
      const Agent* truth = nullptr;
      for (const Agent& a : scene.agents)
        if (a.id == p.agent_id) truth = &a;
      std::printf("\nagent %lld: %s%s\n", static_cast<long long>(p.agent_id),
                  p.fallback ? "FALLBACK: " : "network", p.fallback ? p.fallback_reason.c_str() : "");
      double min_ade = std::numeric_limits<double>::infinity(), min_fde = min_ade;
      for (size_t m = 0; m < p.modes.size(); ++m) {
        const Trajectory& t = p.modes[m];
        const Errors e = score(featurizer, *truth, t_now, cfg.dt, t.points);
        std::printf("  mode %zu  p=%.3f  end (%8.2f, %8.2f)  ADE %6.2f  FDE %6.2f\n", m, t.probability,
                    t.points(t.points.rows() - 1, 0), t.points(t.points.rows() - 1, 1), e.ade, e.fde);
        if (std::isfinite(e.ade)) {
          min_ade = std::min(min_ade, e.ade);
          min_fde = std::min(min_fde, e.fde);
        }
      }
      AgentState now;
      featurizer.state_at(*truth, t_now, now);
      const auto cv = physics_fallback(now, 1, cfg.future_steps, cfg.dt);
      const Errors cve = score(featurizer, *truth, t_now, cfg.dt, cv[0].points);
      if (std::isfinite(min_ade) && std::isfinite(cve.ade)) {
        std::printf("  minADE %.2f  minFDE %.2f   (constant velocity: ADE %.2f  FDE %.2f)\n", min_ade,
                    min_fde, cve.ade, cve.fde);
        min_ade_sum += min_ade;
        min_fde_sum += min_fde;
        cv_ade_sum += cve.ade;
        cv_fde_sum += cve.fde;
        ++scored;
      } else {
        std::printf("  no ground-truth future\n");
      }
    }
    if (scored > 0)
      std::printf("\nmean over %d vehicles: minADE_%d %.2f m, minFDE_%d %.2f m; constant velocity ADE %.2f m, "
                  "FDE %.2f m%s\n",
                  scored, cfg.num_modes, min_ade_sum / scored, cfg.num_modes, min_fde_sum / scored,
                  cv_ade_sum / scored, cv_fde_sum / scored, random ? "  [RANDOM WEIGHTS]" : "");
  } catch (const Error& e) {
    std::fprintf(stderr, "gohome_predict_demo: %s\n", e.what());
    return 1;
  }
  return 0;
}
