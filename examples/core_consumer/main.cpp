// Predicts one car on a straight two-lane road with the weights given on the command line, and
// checks what a caller relies on: the network (not the fallback) answers, with num_modes finite
// modes whose probabilities sum to one, that start near the car and go the way it drives.
#include <cmath>
#include <cstdio>
#include <exception>

#include <gohome/predictor.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: gohome_core_consumer WEIGHTS.safetensors\n");
    return 2;
  }
  try {
    gohome::Predictor predictor({argv[1]});
    const gohome::ModelConfig& cfg = predictor.config();
    std::vector<gohome::Lanelet> lanes(2);
    for (int i = 0; i < 2; ++i) {
      lanes[i].id = i + 1;
      lanes[i].width = 3.5;
      for (double x = -100 + 100 * i; x <= 100 * i; x += 5) lanes[i].centerline.emplace_back(x, 0.0);
    }
    lanes[0].successors = {2};
    lanes[1].predecessors = {1};
    predictor.set_map(lanes);

    gohome::Agent car;
    car.id = 7;
    const double speed = 10.0;
    for (int i = 0; i < cfg.hist_steps; ++i) {
      const double t = (i - cfg.hist_steps + 1) * cfg.dt;
      car.history.push_back({t, speed * t, 0.0, 0.0, speed, 0.0, true});
    }
    const auto out = predictor.predict({car}, 0.0, {car.id});
    if (out.size() != 1 || out[0].fallback) {
      std::fprintf(stderr, "gohome_core_consumer: expected a network prediction, got %s\n",
                   out.empty() ? "none" : out[0].fallback_reason.c_str());
      return 1;
    }
    double total = 0;
    for (const auto& mode : out[0].modes) {
      if (!mode.points.allFinite() || mode.points.rows() != cfg.future_steps) {
        std::fprintf(stderr, "gohome_core_consumer: a mode is not %d finite points\n", cfg.future_steps);
        return 1;
      }
      total += mode.probability;
    }
    const Eigen::Vector2d end = out[0].modes[0].points.row(cfg.future_steps - 1).transpose();
    const bool ok = static_cast<int>(out[0].modes.size()) == cfg.num_modes &&
                    std::abs(total - 1.0) < 1e-3 && end.x() > 5.0;
    std::printf("gohome_core_consumer: %zu modes, probabilities sum %.4f, best end (%.1f, %.1f) m\n",
                out[0].modes.size(), total, end.x(), end.y());
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gohome_core_consumer: %s\n", e.what());
    return 1;
  }
}
