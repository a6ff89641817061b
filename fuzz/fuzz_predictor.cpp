// libFuzzer harness: the agent side of the scene conversion, end to end. Arbitrary agents
// (states from edge cases, times out of order, repeated ids, invalid states, absurd sizes) on a
// fixed synthetic map go through Predictor::predict with rejections. The contract checked:
// every target is either rejected or predicted, never both; predictions have num_modes modes with
// finite points and probabilities in [0, 1] summing to at most 1; refused agents are exactly
// those check_agents refuses.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "byte_reader.hpp"
#include "random_predictor.hpp"
#include "gohome/errors.hpp"
#include "gohome/input_check.hpp"
#include "gohome/predictor.hpp"
#include "gohome/sim/synthetic.hpp"

namespace {

struct Fixture {
  std::unique_ptr<gohome::Predictor> predictor = gohome::fuzz::random_predictor(3);
  gohome::Scene scene;
  Fixture() {
    gohome::synthetic::Options opt;
    opt.seed = 5;
    opt.num_agents = 4;
    scene = gohome::synthetic::generate(opt);
    predictor->set_map(scene.lanelets);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Fixture fx;
  gohome::fuzz::ByteReader in(data, size);
  std::vector<gohome::Agent> agents;
  // Some of the generator's own agents (realistic context), then fuzzed ones.
  for (const gohome::Agent& a : fx.scene.agents)
    if (in.flag()) agents.push_back(a);
  for (int n = in.small(5); n > 0; --n) {
    gohome::Agent a;
    a.id = in.small(8);
    a.cls = static_cast<gohome::AgentClass>(in.small(7));
    a.length = in.flag() ? 4.5 : in.number(10);
    a.width = in.flag() ? 1.8 : in.number(3);
    double t = 2.0, x = in.number(30), y = in.number(30);
    for (int k = in.small(14); k > 0; --k) {
      gohome::AgentState s;
      t += in.small(4) == 0 ? in.number(0.2) : 0.1;
      x += in.flag() ? 1.0 : in.number(2);
      y += in.flag() ? 0.0 : in.number(1);
      s.t = t;
      s.x = x;
      s.y = y;
      s.yaw = in.flag() ? 0.0 : in.number(4);
      s.vx = in.flag() ? 10.0 : in.number(20);
      s.vy = in.flag() ? 0.0 : in.number(5);
      s.valid = in.small(6) != 0;
      a.history.push_back(s);
    }
    agents.push_back(a);
  }
  std::vector<int64_t> targets;
  for (const gohome::Agent& a : agents)
    if (in.flag()) targets.push_back(a.id);
  const double t_now = in.flag() ? 3.0 : 2.0 + in.number(1);

  std::vector<gohome::Rejection> rejected, expected;
  std::vector<int64_t> scratch;
  gohome::check_agents(agents, expected, scratch);
  std::vector<gohome::Prediction> preds;
  try {
    preds = fx.predictor->predict(agents, t_now, targets, gohome::PredictOptions{}, rejected);
  } catch (const gohome::InputError&) {
    return 0;  // a non-finite t_now, for one
  }
  std::set<int64_t> refused, predicted;
  for (size_t i = 0; i < expected.size(); ++i)
    if (i >= rejected.size() || rejected[i].agent_id != expected[i].agent_id) std::abort();
  for (const auto& r : rejected) refused.insert(r.agent_id);
  const int K = fx.predictor->config().num_modes;
  for (const gohome::Prediction& p : preds) {
    if (refused.count(p.agent_id) || !predicted.insert(p.agent_id).second) std::abort();
    if (static_cast<int>(p.modes.size()) != K) std::abort();
    double total = 0;
    for (const auto& m : p.modes) {
      if (!m.points.allFinite() || !(m.probability >= 0 && m.probability <= 1 + 1e-6)) std::abort();
      total += m.probability;
    }
    if (total > 1 + 1e-4) std::abort();
  }
  for (int64_t id : targets)
    if (!refused.count(id) && !predicted.count(id)) std::abort();
  return 0;
}
