// The input checks: each field, each bound, NaN told apart from out of bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include "gohome/input_check.hpp"

namespace {

using namespace gohome;

Agent straight_track(int64_t id, int n = 10) {
  Agent a;
  a.id = id;
  for (int k = 0; k < n; ++k) {
    AgentState s;
    s.t = 0.1 * k;
    s.x = 500000.0 + 1.0 * k;  // UTM-sized coordinates are fine
    s.y = 5400000.0;
    s.vx = 10;
    a.history.push_back(s);
  }
  return a;
}

struct Outcome {
  bool ok;
  InputFault cause;
  std::string detail;
};

Outcome check(const Agent& a) {
  InputFault cause = InputFault::NoStateNow;  // none of the causes check_agent gives
  std::string detail;
  const bool ok = check_agent(a, cause, detail);
  return {ok, cause, detail};
}

TEST(InputCheck, CleanTrackPasses) { EXPECT_TRUE(check(straight_track(1)).ok); }

TEST(InputCheck, EachStateFieldIsCheckedForNonFiniteAndBounds) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    double AgentState::*field;
    const char* name;
    double bad_finite;
  };
  for (const Case& c : {Case{&AgentState::x, "x", 2e7}, Case{&AgentState::y, "y", -2e7},
                        Case{&AgentState::yaw, "yaw", 1e30}, Case{&AgentState::vx, "vx", 150.0},
                        Case{&AgentState::vy, "vy", -150.0}}) {
    for (double v : {nan, inf, -inf}) {
      Agent a = straight_track(1);
      a.history[4].*c.field = v;
      const Outcome o = check(a);
      EXPECT_FALSE(o.ok) << c.name << " = " << v;
      EXPECT_EQ(o.cause, InputFault::NonFinite) << c.name;
      EXPECT_EQ(o.detail.rfind(std::string(c.name) + " = ", 0), 0u) << o.detail;
      EXPECT_NE(o.detail.find("t = 0.400"), std::string::npos) << o.detail;
    }
    Agent a = straight_track(1);
    a.history[4].*c.field = c.bad_finite;
    const Outcome o = check(a);
    EXPECT_FALSE(o.ok) << c.name;
    EXPECT_EQ(o.cause, InputFault::OutOfBounds) << c.name;
  }
}

TEST(InputCheck, BoundsAreInclusiveAndSpeedIsTheNorm) {
  Agent a = straight_track(1);
  a.history[2].x = InputLimits::max_abs_coordinate;
  a.history[3].yaw = -InputLimits::max_abs_yaw;
  EXPECT_TRUE(check(a).ok);
  // Each component below the bound, the norm above it.
  const double c = 0.8 * InputLimits::max_speed;
  a.history[5].vx = c;
  a.history[5].vy = c;
  const Outcome o = check(a);
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.cause, InputFault::OutOfBounds);
  EXPECT_EQ(o.detail.rfind("speed = ", 0), 0u) << o.detail;
}

TEST(InputCheck, InvalidStatesCarryNoDataAndAreNotChecked) {
  Agent a = straight_track(1);
  a.history[3].valid = false;
  a.history[3].x = std::numeric_limits<double>::quiet_NaN();
  a.history[3].vx = 1e9;
  EXPECT_TRUE(check(a).ok);
}

TEST(InputCheck, TimesMustBeFiniteAndStrictlyIncreasing) {
  Agent back = straight_track(1);
  back.history[5].t = back.history[3].t;
  Outcome o = check(back);
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.cause, InputFault::TimeOrder);
  Agent repeat = straight_track(1);
  repeat.history[5].t = repeat.history[4].t;
  EXPECT_EQ(check(repeat).cause, InputFault::TimeOrder);
  Agent nan_time = straight_track(1);
  nan_time.history[5].t = std::numeric_limits<double>::quiet_NaN();
  nan_time.history[5].valid = false;  // even on an invalid state: the order depends on it
  EXPECT_EQ(check(nan_time).cause, InputFault::NonFinite);
  Agent far_future = straight_track(1);
  far_future.history.back().t = 2 * InputLimits::max_abs_time;
  EXPECT_EQ(check(far_future).cause, InputFault::OutOfBounds);
}

TEST(InputCheck, SizesMustBeInBounds) {
  for (auto [length, width, ok] : {std::make_tuple(0.0, 0.0, true), std::make_tuple(50.0, 10.0, true),
                                   std::make_tuple(-1.0, 1.8, false), std::make_tuple(4.5, -0.1, false),
                                   std::make_tuple(51.0, 1.8, false), std::make_tuple(4.5, 11.0, false),
                                   std::make_tuple(std::nan(""), 1.8, false)}) {
    Agent a = straight_track(1);
    a.length = length;
    a.width = width;
    const Outcome o = check(a);
    EXPECT_EQ(o.ok, ok) << length << " x " << width;
    if (!ok) EXPECT_EQ(o.cause, InputFault::BadSize);
  }
}

TEST(InputCheck, RepeatedIdsRejectEveryAgentWithTheIdInAgentOrder) {
  std::vector<Agent> agents = {straight_track(1), straight_track(2), straight_track(1), straight_track(3)};
  agents[3].history[0].x = std::numeric_limits<double>::infinity();
  std::vector<Rejection> out;
  std::vector<int64_t> scratch;
  check_agents(agents, out, scratch);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].agent_id, 1);
  EXPECT_EQ(out[0].cause, InputFault::DuplicateId);
  EXPECT_EQ(out[1].agent_id, 1);
  EXPECT_EQ(out[2].agent_id, 3);
  EXPECT_EQ(out[2].cause, InputFault::NonFinite);
  EXPECT_EQ(to_string(out[2]), "agent 3: non-finite value (x = inf at t = 0.000)");
  // check_agents appends: the caller clears.
  check_agents(agents, out, scratch);
  EXPECT_EQ(out.size(), 6u);
}

}  // namespace

// check_agent tests each state with one combined comparison first and names the cause with the
// per-field tests only when it fails: the two must agree on every value, boundaries included.
TEST(InputCheck, QuickTestAgreesWithTheNamedTests) {
  using L = InputLimits;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<double> coords{0, -L::max_abs_coordinate, L::max_abs_coordinate,
                                   std::nextafter(L::max_abs_coordinate, inf), nan, -inf};
  const std::vector<double> yaws{0.5, L::max_abs_yaw, std::nextafter(-L::max_abs_yaw, -inf), nan, inf};
  const double edge = L::max_speed / std::sqrt(2.0);
  const std::vector<double> speeds{0, -L::max_speed, L::max_speed, std::nextafter(L::max_speed, inf),
                                   edge, std::nextafter(edge, inf), std::nextafter(edge, 0.0), nan, inf};
  int checked = 0, rejected = 0;
  for (double x : coords)
    for (double yaw : yaws)
      for (double vx : speeds)
        for (double vy : speeds)
          for (bool valid : {true, false}) {
            Agent a = straight_track(1, 3);
            AgentState& s = a.history[1];
            s.x = x, s.yaw = yaw, s.vx = vx, s.vy = vy, s.valid = valid;
            InputFault state_cause = InputFault::NoStateNow;
            std::string state_detail;
            const bool state_ok = check_state(s, state_cause, state_detail);
            const Outcome o = check(a);
            ASSERT_EQ(o.ok, state_ok) << "x " << x << " yaw " << yaw << " vx " << vx << " vy " << vy;
            if (!o.ok) {
              EXPECT_EQ(o.cause, state_cause);
              EXPECT_EQ(o.detail, state_detail);
              ++rejected;
            }
            ++checked;
          }
  EXPECT_GT(rejected, 0);
  EXPECT_LT(rejected, checked);
}
