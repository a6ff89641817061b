// Predictor end to end on synthetic scenes with random weights.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include <unistd.h>

#include "gohome/errors.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/lane_graph.hpp"
#include "gohome/model.hpp"
#include "gohome/predictor.hpp"
#include "gohome/sim/synthetic.hpp"
#include "gohome/weights.hpp"

namespace {

namespace fs = std::filesystem;
using namespace gohome;

std::string temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("gohome_test_predictor_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

std::string write_random_weights(const ModelConfig& cfg, unsigned seed, const std::string& name) {
  const std::string path = temp_path(name);
  WeightsFile::save(path, cfg, Model::random_tensors(cfg, seed));
  return path;
}

constexpr double kNow = 3.0;

class PredictorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    weights_ = new std::string(write_random_weights(ModelConfig{}, 7, "a.safetensors"));
    synthetic::Options opt;
    opt.layout = synthetic::Layout::Intersection4;
    opt.seed = 11;
    opt.num_agents = 8;
    scene_ = new Scene(synthetic::generate(opt));
  }
  static void TearDownTestSuite() {
    fs::remove_all(fs::path(*weights_).parent_path());
    delete weights_;
    delete scene_;
  }
  // Ids of the vehicles with a valid state at kNow.
  static std::vector<int64_t> live_vehicles(const Predictor& p) {
    Featurizer f(p.config());
    std::vector<int64_t> ids;
    for (const Agent& a : scene_->agents) {
      AgentState s;
      if (a.cls == AgentClass::Vehicle && f.state_at(a, kNow, s)) ids.push_back(a.id);
    }
    return ids;
  }
  static const Agent& agent(int64_t id) {
    for (const Agent& a : scene_->agents)
      if (a.id == id) return a;
    throw std::runtime_error("no agent");
  }

  static std::string* weights_;
  static Scene* scene_;
};
std::string* PredictorTest::weights_ = nullptr;
Scene* PredictorTest::scene_ = nullptr;

TEST_F(PredictorTest, EveryTargetGetsKModesEndingOnTheHeatmapInTheWorldFrame) {
  Predictor predictor({*weights_});
  const ModelConfig& cfg = predictor.config();
  predictor.set_map(scene_->lanelets);
  const auto ids = live_vehicles(predictor);
  ASSERT_GE(ids.size(), 3u);
  PredictOptions opt;
  opt.return_heatmap = true;
  const auto preds = predictor.predict(scene_->agents, kNow, ids, opt);
  ASSERT_EQ(preds.size(), ids.size());
  Featurizer featurizer(cfg);
  int network = 0;
  for (size_t i = 0; i < preds.size(); ++i) {
    const Prediction& p = preds[i];
    EXPECT_EQ(p.agent_id, ids[i]);
    AgentState now;
    ASSERT_TRUE(featurizer.state_at(agent(ids[i]), kNow, now));
    EXPECT_NEAR(p.frame.x, now.x, 1e-9);
    EXPECT_NEAR(p.frame.y, now.y, 1e-9);
    ASSERT_EQ(static_cast<int>(p.modes.size()), cfg.num_modes);
    double sum = 0;
    for (size_t m = 0; m < p.modes.size(); ++m) {
      const Trajectory& t = p.modes[m];
      sum += t.probability;
      ASSERT_EQ(t.points.rows(), cfg.future_steps);
      ASSERT_EQ(t.points.cols(), 2);
      EXPECT_TRUE(t.points.allFinite());
      if (m > 0) {
        EXPECT_LE(t.probability, p.modes[m - 1].probability);
      }
      // The first point lies within the encoded square around the target (a wrong frame would
      // put it near the world origin or mirrored).
      const Vec2 first = p.frame.to_local(t.points.row(0).transpose());
      EXPECT_LE(first.cwiseAbs().maxCoeff(), cfg.input_range / 2) << "agent " << p.agent_id;
    }
    EXPECT_NEAR(sum, 1.0, 1e-9);
    if (p.fallback) {
      EXPECT_FALSE(p.fallback_reason.empty());
      continue;
    }
    ++network;
    ASSERT_TRUE(p.heatmap.has_value());
    // Each mode with probability > 0 ends on a heatmap pixel centre that holds mass.
    const Heatmap& h = *p.heatmap;
    for (const Trajectory& t : p.modes) {
      if (t.probability == 0) continue;
      const Vec2 end = p.frame.to_local(t.points.row(cfg.future_steps - 1).transpose());
      const int px = h.geometry.index(end.x(), end.y());
      ASSERT_GE(px, 0);
      EXPECT_GT(h.values[px], 0.f);
      EXPECT_NEAR((h.geometry.center(px) - end).norm(), 0.0, 1e-6);
    }
  }
  EXPECT_GT(network, 0) << "every target fell back; the test scene exercises nothing";
}

TEST_F(PredictorTest, RepeatedPredictionsAreIdentical) {
  Predictor predictor({*weights_});
  predictor.set_map(scene_->lanelets);
  const auto ids = live_vehicles(predictor);
  const auto a = predictor.predict(scene_->agents, kNow, ids);
  const auto b = predictor.predict(scene_->agents, kNow, {ids.back(), ids.front()});
  const auto c = predictor.predict(scene_->agents, kNow, ids);
  ASSERT_EQ(a.size(), c.size());
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t m = 0; m < a[i].modes.size(); ++m) {
      EXPECT_EQ(a[i].modes[m].probability, c[i].modes[m].probability);
      EXPECT_EQ(a[i].modes[m].points, c[i].modes[m].points);
    }
  EXPECT_EQ(b[0].modes[0].points, a.back().modes[0].points);
}

TEST_F(PredictorTest, UncoveredClassFallsBackToConstantVelocityFirst) {
  Predictor predictor({*weights_});
  predictor.set_map(scene_->lanelets);
  const int64_t id = live_vehicles(predictor).front();
  std::vector<Agent> agents = scene_->agents;
  for (Agent& a : agents)
    if (a.id == id) a.cls = AgentClass::Pedestrian;
  const auto preds = predictor.predict(agents, kNow, {id});
  ASSERT_EQ(preds.size(), 1u);
  const Prediction& p = preds[0];
  EXPECT_TRUE(p.fallback);
  EXPECT_NE(p.fallback_reason.find("pedestrian"), std::string::npos) << p.fallback_reason;
  EXPECT_FALSE(p.heatmap.has_value());
  ASSERT_EQ(static_cast<int>(p.modes.size()), predictor.config().num_modes);
  AgentState now;
  ASSERT_TRUE(Featurizer(predictor.config()).state_at(agent(id), kNow, now));
  const double dt = predictor.config().dt;
  EXPECT_NEAR(p.modes[0].points(0, 0), now.x + now.vx * dt, 1e-9);
  EXPECT_NEAR(p.modes[0].points(0, 1), now.y + now.vy * dt, 1e-9);
  const int last = predictor.config().future_steps - 1;
  EXPECT_NEAR(p.modes[0].points(last, 0), now.x + now.vx * (last + 1) * dt, 1e-9);
}

TEST_F(PredictorTest, TargetFarFromEveryLaneFallsBack) {
  Predictor predictor({*weights_});
  predictor.set_map(scene_->lanelets);
  const int64_t id = live_vehicles(predictor).front();
  std::vector<Agent> agents = scene_->agents;
  Agent far = agent(id);
  far.id = 999999;
  for (AgentState& s : far.history) s.x += 5000.0;
  agents.push_back(far);
  const auto preds = predictor.predict(agents, kNow, {far.id, id});
  EXPECT_TRUE(preds[0].fallback);
  EXPECT_NE(preds[0].fallback_reason.find("nearest lane"), std::string::npos) << preds[0].fallback_reason;
  EXPECT_EQ(static_cast<int>(preds[0].modes.size()), predictor.config().num_modes);
  // The same agent back on the road is served by the network.
  EXPECT_FALSE(preds[1].fallback) << preds[1].fallback_reason;
  // A generous max_lane_distance hands the far target to the network path; with no lane in the
  // input square it still falls back, for that reason.
  PredictOptions loose;
  loose.max_lane_distance = 1e6;
  const auto again = predictor.predict(agents, kNow, {far.id}, loose);
  EXPECT_TRUE(again[0].fallback);
  EXPECT_NE(again[0].fallback_reason.find("no lane"), std::string::npos) << again[0].fallback_reason;
}

TEST_F(PredictorTest, StationaryTargetOffTheLanesFallsBackAsParked) {
  Predictor predictor({*weights_});
  predictor.set_map(scene_->lanelets);
  const ModelConfig& cfg = predictor.config();
  const LaneGraph graph = LaneGraph::build(scene_->lanelets, cfg);
  const int64_t id = live_vehicles(predictor).front();
  AgentState now;
  ASSERT_TRUE(Featurizer(cfg).state_at(agent(id), kNow, now));
  // A spot beside the road: beyond the rasters' reach (raster_width / 2) of every lane, well
  // inside max_lane_distance.
  const double reach = 0.5 * cfg.raster_width;
  Vec2 spot(now.x, now.y);
  bool found = false;
  for (double off = reach + 0.5; off < 8.0 && !found; off += 0.25)
    for (double side : {1.0, -1.0}) {
      const Vec2 p(now.x - side * off * std::sin(now.yaw), now.y + side * off * std::cos(now.yaw));
      const double d = graph.distance_to_nearest_lane(p);
      if (d > reach + 0.5 && d < 5.0) {
        spot = p;
        found = true;
        break;
      }
    }
  ASSERT_TRUE(found);
  auto placed = [&](int64_t new_id, const Vec2& where, double speed) {
    Agent a = agent(id);
    a.id = new_id;
    for (AgentState& s : a.history) {
      s.x = where.x() + speed * std::cos(now.yaw) * (s.t - kNow);
      s.y = where.y() + speed * std::sin(now.yaw) * (s.t - kNow);
      s.yaw = now.yaw;
      s.vx = speed * std::cos(now.yaw);
      s.vy = speed * std::sin(now.yaw);
    }
    return a;
  };
  std::vector<Agent> agents = scene_->agents;
  agents.push_back(placed(900001, spot, 0.0));                   // parked beside the road
  agents.push_back(placed(900002, spot, 6.0));                   // moving at the same spot
  agents.push_back(placed(900003, Vec2(now.x, now.y), 0.0));      // standing on its lane
  const auto preds = predictor.predict(agents, kNow, {900001, 900002, 900003});
  EXPECT_TRUE(preds[0].fallback);
  EXPECT_NE(preds[0].fallback_reason.find("parked off the lanes"), std::string::npos) << preds[0].fallback_reason;
  // Physics modes of a car at rest stay where it is.
  const Trajectory& best = preds[0].modes[0];
  EXPECT_LT((best.points.row(best.points.rows() - 1).transpose() - Eigen::Vector2d(spot.x(), spot.y())).norm(), 0.05);
  EXPECT_FALSE(preds[1].fallback) << preds[1].fallback_reason;
  EXPECT_FALSE(preds[2].fallback) << preds[2].fallback_reason;
  // parked_speed 0 turns the rule off: the network serves the parked car.
  PredictOptions off;
  off.parked_speed = 0.0;
  EXPECT_FALSE(predictor.predict(agents, kNow, {900001}, off)[0].fallback);
}

TEST_F(PredictorTest, NewTrackFallsBackUntilItHasMinHistoryStates) {
  Predictor predictor({*weights_});
  const ModelConfig& cfg = predictor.config();
  predictor.set_map(scene_->lanelets);
  const int64_t id = live_vehicles(predictor).front();
  ASSERT_FALSE(predictor.predict(scene_->agents, kNow, {id})[0].fallback);
  const PredictOptions defaults;
  ASSERT_GT(defaults.min_history, 1);
  // The same car, seen only for its last `keep` states (dt apart, as the scene samples them).
  for (int keep = 1; keep <= cfg.hist_steps; ++keep) {
    std::vector<Agent> agents = scene_->agents;
    for (Agent& a : agents) {
      if (a.id != id) continue;
      a.history.erase(std::remove_if(a.history.begin(), a.history.end(),
                                     [&](const AgentState& st) {
                                       return st.t < kNow - (keep - 0.5) * cfg.dt || st.t > kNow + 1e-9;
                                     }),
                      a.history.end());
      ASSERT_EQ(static_cast<int>(a.history.size()), keep);
    }
    SCOPED_TRACE("states kept: " + std::to_string(keep));
    const Prediction p = predictor.predict(agents, kNow, {id})[0];
    EXPECT_EQ(p.fallback, keep < defaults.min_history) << p.fallback_reason;
    if (p.fallback)
      EXPECT_NE(p.fallback_reason.find("history of " + std::to_string(keep) + " of "), std::string::npos)
          << p.fallback_reason;
    PredictOptions off;
    off.min_history = 1;  // the rule off: the network serves even a single state
    EXPECT_FALSE(predictor.predict(agents, kNow, {id}, off)[0].fallback);
  }
}

TEST_F(PredictorTest, RejectsMinHistoryOutsideTheModelsHistory) {
  Predictor predictor({*weights_});
  predictor.set_map(scene_->lanelets);
  const int64_t id = live_vehicles(predictor).front();
  for (int bad : {0, -3, predictor.config().hist_steps + 1}) {
    SCOPED_TRACE("min_history " + std::to_string(bad));
    PredictOptions options;
    options.min_history = bad;
    EXPECT_THROW(options.validate(predictor.config()), InputError);
    try {
      predictor.predict(scene_->agents, kNow, {id}, options);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("min_history"), std::string::npos) << e.what();
    }
  }
  PredictOptions all;
  all.min_history = predictor.config().hist_steps;
  EXPECT_NO_THROW(all.validate(predictor.config()));
}

TEST_F(PredictorTest, RejectsNegativeOrNanOptions) {
  Predictor predictor({*weights_});
  predictor.set_map(scene_->lanelets);
  const int64_t id = live_vehicles(predictor).front();
  for (double bad : {-1.0, std::numeric_limits<double>::quiet_NaN()}) {
    PredictOptions lane;
    lane.max_lane_distance = bad;
    PredictOptions parked;
    parked.parked_speed = bad;
    const std::pair<PredictOptions, const char*> cases[] = {{lane, "max_lane_distance"},
                                                            {parked, "parked_speed"}};
    for (const auto& [options, name] : cases) {
      SCOPED_TRACE(std::string(name) + " = " + std::to_string(bad));
      for (int call = 0; call < 2; ++call) {  // validate() alone (the nodelet's start-up), predict()
        try {
          if (call == 0)
            options.validate();
          else
            predictor.predict(scene_->agents, kNow, {id}, options);
          ADD_FAILURE() << "accepted";
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
        }
      }
    }
  }
  EXPECT_NO_THROW(PredictOptions().validate());
  PredictOptions zero;  // 0 is allowed for both: the rules' "off" and "at the lane"
  zero.max_lane_distance = zero.parked_speed = 0;
  EXPECT_NO_THROW(zero.validate());
}

TEST_F(PredictorTest, EmptyMapFallsBack) {
  Predictor predictor({*weights_});
  Featurizer f(predictor.config());
  const auto ids = live_vehicles(predictor);
  const auto preds = predictor.predict(scene_->agents, kNow, {ids.front()});
  EXPECT_TRUE(preds[0].fallback);
  EXPECT_EQ(preds[0].fallback_reason, "empty map");
}

TEST_F(PredictorTest, UnknownIdOrNoStateThrows) {
  Predictor predictor({*weights_});
  predictor.set_map(scene_->lanelets);
  EXPECT_THROW(predictor.predict(scene_->agents, kNow, {-12345}), InputError);
  try {
    predictor.predict(scene_->agents, kNow, {-12345});
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("-12345"), std::string::npos) << e.what();
  }
  const int64_t id = live_vehicles(predictor).front();
  EXPECT_THROW(predictor.predict(scene_->agents, 1e6, {id}), InputError);
}

TEST_F(PredictorTest, EnsembleOfIdenticalModelsEqualsTheSingleModel) {
  Predictor single({*weights_});
  Predictor pair({*weights_, *weights_}, {0.3, 0.7});
  single.set_map(scene_->lanelets);
  pair.set_map(scene_->lanelets);
  const auto ids = live_vehicles(single);
  PredictOptions opt;
  opt.return_heatmap = true;
  const auto a = single.predict(scene_->agents, kNow, ids, opt);
  const auto b = pair.predict(scene_->agents, kNow, ids, opt);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].fallback, b[i].fallback);
    ASSERT_EQ(a[i].modes.size(), b[i].modes.size());
    for (size_t m = 0; m < a[i].modes.size(); ++m) {
      EXPECT_NEAR(a[i].modes[m].probability, b[i].modes[m].probability, 1e-5);
      EXPECT_LT((a[i].modes[m].points - b[i].modes[m].points).cwiseAbs().maxCoeff(), 1e-4);
    }
    if (a[i].heatmap) {
      ASSERT_TRUE(b[i].heatmap);
      EXPECT_EQ(a[i].heatmap->support, b[i].heatmap->support);
      for (int px : a[i].heatmap->support)
        EXPECT_NEAR(a[i].heatmap->values[px], b[i].heatmap->values[px], 1e-6);
    }
  }
}

TEST_F(PredictorTest, InconsistentWeightsFilesNameTheField) {
  // An ensemble of the fixture's weights and weights of `cfg` is refused, naming `field`.
  const auto expect_refused = [&](const ModelConfig& cfg, int seed, const char* file, const char* field) {
    const std::string path = write_random_weights(cfg, seed, file);
    try {
      Predictor p({*weights_, path});
      ADD_FAILURE() << "expected WeightsError naming " << field;
    } catch (const WeightsError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  ModelConfig other;
  other.future_steps = 20;
  expect_refused(other, 3, "b.safetensors", "future_steps");
  // One lane graph serves every model of an ensemble: they must split lanes alike.
  ModelConfig split;
  split.lane_max_width = 8.0;
  expect_refused(split, 5, "d.safetensors", "lane_max_width");
  // A model of another width but the same features and outputs may join the ensemble.
  ModelConfig wider;
  wider.mlp_hidden = 32;
  const std::string ok = write_random_weights(wider, 4, "c.safetensors");
  EXPECT_NO_THROW(Predictor({*weights_, ok}));
  EXPECT_THROW(Predictor({}), InputError);
  EXPECT_THROW(Predictor({*weights_}, {1.0, 2.0}), InputError);
}

TEST_F(PredictorTest, ScenePredictSetsTheMapFromTheScene) {
  Predictor from_scene({*weights_});
  Predictor explicit_map({*weights_});
  explicit_map.set_map(scene_->lanelets);
  Scene scene = *scene_;
  scene.current_time = kNow;
  const auto ids = live_vehicles(from_scene);
  const auto a = from_scene.predict(scene, ids);
  const auto b = explicit_map.predict(scene_->agents, kNow, ids);
  EXPECT_FALSE(from_scene.graph().empty());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].modes[0].points, b[i].modes[0].points);
}

}  // namespace

namespace {

// A copy of agent `of`, 3 m to its left, under a new id: near enough to be in its features.
Agent neighbour_of(const Agent& of, int64_t id) {
  Agent a = of;
  a.id = id;
  for (AgentState& s : a.history) {
    s.x -= 3 * std::sin(s.yaw);
    s.y += 3 * std::cos(s.yaw);
  }
  return a;
}

void expect_same(const std::vector<Prediction>& a, const std::vector<Prediction>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].agent_id, b[i].agent_id);
    ASSERT_EQ(a[i].modes.size(), b[i].modes.size());
    for (size_t m = 0; m < a[i].modes.size(); ++m) {
      EXPECT_EQ(a[i].modes[m].probability, b[i].modes[m].probability);
      EXPECT_EQ(a[i].modes[m].points, b[i].modes[m].points);
    }
  }
}

bool differ(const std::vector<Prediction>& a, const std::vector<Prediction>& b) {
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t m = 0; m < a[i].modes.size(); ++m)
      if (a[i].modes[m].points != b[i].modes[m].points ||
          a[i].modes[m].probability != b[i].modes[m].probability)
        return true;
  return false;
}

}  // namespace

TEST_F(PredictorTest, ABadAgentChangesNoOtherPrediction) {
  Predictor predictor({*weights_});
  predictor.set_map(scene_->lanelets);
  const auto ids = live_vehicles(predictor);
  const auto without = predictor.predict(scene_->agents, kNow, ids);
  const Agent good = neighbour_of(agent(ids.front()), 900);
  {  // The neighbour matters when it is good, so the checks below can fail.
    std::vector<Agent> agents = scene_->agents;
    agents.push_back(good);
    ASSERT_TRUE(differ(predictor.predict(agents, kNow, ids), without));
  }
  // Each fault sits in a history step that the features read (0.5 s before t_now).
  const size_t k = [&] {
    for (size_t i = 0; i < good.history.size(); ++i)
      if (std::abs(good.history[i].t - (kNow - 0.5)) < 1e-6) return i;
    return good.history.size();
  }();
  ASSERT_LT(k, good.history.size());
  struct Fault {
    InputFault cause;
    void (*apply)(Agent&, size_t);
  };
  const Fault faults[] = {
      {InputFault::NonFinite, [](Agent& a, size_t i) { a.history[i].x = std::nan(""); }},
      {InputFault::NonFinite, [](Agent& a, size_t i) { a.history[i].vy = INFINITY; }},
      {InputFault::OutOfBounds, [](Agent& a, size_t i) { a.history[i].y = 1e30; }},
      {InputFault::OutOfBounds, [](Agent& a, size_t i) { a.history[i].vx = 400; }},
      {InputFault::TimeOrder, [](Agent& a, size_t i) { a.history[i].t = a.history[i - 2].t; }},
      {InputFault::BadSize, [](Agent& a, size_t) { a.width = -1; }},
  };
  for (const Fault& f : faults) {
    std::vector<Agent> agents = scene_->agents;
    agents.insert(agents.begin() + 1, good);
    f.apply(agents[1], k);
    std::vector<Rejection> rejected;
    const auto served = predictor.predict(agents, kNow, ids, PredictOptions{}, rejected);
    ASSERT_EQ(rejected.size(), 1u) << to_string(f.cause);
    EXPECT_EQ(rejected[0].agent_id, 900);
    EXPECT_EQ(rejected[0].cause, f.cause);
    expect_same(served, without);
    try {
      predictor.predict(agents, kNow, ids);
      ADD_FAILURE() << "the strict predict took a bad agent: " << to_string(f.cause);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("agent 900: " + std::string(to_string(f.cause))), std::string::npos)
          << e.what();
    }
  }
}

TEST_F(PredictorTest, BadOrAmbiguousTargetsGetNoPredictionAndTheRestAreServed) {
  Predictor predictor({*weights_});
  predictor.set_map(scene_->lanelets);
  const auto ids = live_vehicles(predictor);
  ASSERT_GE(ids.size(), 3u);
  const std::vector<int64_t> rest(ids.begin() + 2, ids.end());
  std::vector<Agent> without_bad;
  for (const Agent& a : scene_->agents)
    if (a.id != ids[0] && a.id != ids[1]) without_bad.push_back(a);
  const auto expected = predictor.predict(without_bad, kNow, rest);
  ASSERT_TRUE(differ(expected, predictor.predict(scene_->agents, kNow, rest)));  // so this can fail

  std::vector<Agent> agents;
  for (const Agent& a : scene_->agents) {
    agents.push_back(a);
    if (a.id == ids[0]) agents.back().history.back().yaw = std::nan("");
  }
  agents.push_back(agent(ids[1]));  // ids[1] twice: which one is meant cannot be told
  agents.back().history.front().x += 50;
  std::vector<Rejection> rejected;
  const auto served = predictor.predict(agents, kNow, ids, PredictOptions{}, rejected);
  expect_same(served, expected);
  ASSERT_EQ(rejected.size(), 3u);
  EXPECT_EQ(rejected[0].agent_id, ids[0]);
  EXPECT_EQ(rejected[0].cause, InputFault::NonFinite);
  for (int r : {1, 2}) {
    EXPECT_EQ(rejected[r].agent_id, ids[1]);
    EXPECT_EQ(rejected[r].cause, InputFault::DuplicateId);
  }
  // A target without a state at t_now is a rejection here, not an error for the whole call.
  const auto late = predictor.predict(scene_->agents, 1e6, {ids[0]}, PredictOptions{}, rejected);
  EXPECT_TRUE(late.empty());
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].cause, InputFault::NoStateNow);
  // An id that is nowhere is the caller's mistake.
  EXPECT_THROW(predictor.predict(scene_->agents, kNow, {-1}, PredictOptions{}, rejected), InputError);
}
