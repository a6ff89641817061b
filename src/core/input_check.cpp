#include "gohome/input_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

namespace gohome {
namespace {

std::string at_time(const char* field, double v, double t) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s = %g at t = %.3f", field, v, t);
  return buf;
}

// Non-finite first, so that a NaN is never reported as out of bounds.
bool check_value(const char* field, double v, double bound, double t, InputFault& cause,
                 std::string& detail) {
  if (!std::isfinite(v)) {
    cause = InputFault::NonFinite;
  } else if (std::abs(v) > bound) {
    cause = InputFault::OutOfBounds;
  } else {
    return true;
  }
  detail = at_time(field, v, t);
  return false;
}

}  // namespace

const char* to_string(InputFault f) {
  switch (f) {
    case InputFault::NonFinite: return "non-finite value";
    case InputFault::OutOfBounds: return "value beyond the input bounds";
    case InputFault::TimeOrder: return "history times not strictly increasing";
    case InputFault::DuplicateId: return "agent id given twice";
    case InputFault::BadSize: return "length or width out of bounds";
    case InputFault::NoStateNow: return "no valid state at t_now";
  }
  return "unknown input fault";
}

bool check_state(const AgentState& s, InputFault& cause, std::string& detail) {
  if (!s.valid) return true;
  using L = InputLimits;
  if (!check_value("x", s.x, L::max_abs_coordinate, s.t, cause, detail) ||
      !check_value("y", s.y, L::max_abs_coordinate, s.t, cause, detail) ||
      !check_value("yaw", s.yaw, L::max_abs_yaw, s.t, cause, detail) ||
      !check_value("vx", s.vx, L::max_speed, s.t, cause, detail) ||
      !check_value("vy", s.vy, L::max_speed, s.t, cause, detail))
    return false;
  // |vx|, |vy| <= max_speed here, so the square cannot overflow: no hypot needed.
  if (s.vx * s.vx + s.vy * s.vy <= L::max_speed * L::max_speed) return true;
  cause = InputFault::OutOfBounds;
  detail = at_time("speed", std::sqrt(s.vx * s.vx + s.vy * s.vy), s.t);
  return false;
}

bool check_size(double length, double width, InputFault& cause, std::string& detail) {
  using L = InputLimits;
  for (auto [name, v, bound] : {std::make_tuple("length", length, L::max_length),
                                std::make_tuple("width", width, L::max_width)}) {
    if (!(v >= 0 && v <= bound)) {  // NaN fails here too
      cause = InputFault::BadSize;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%s = %g", name, v);
      detail = buf;
      return false;
    }
  }
  return true;
}

bool check_agent(const Agent& a, InputFault& cause, std::string& detail) {
  using L = InputLimits;
  if (!check_size(a.length, a.width, cause, detail)) return false;
  // One branch-free test per state first (a comparison with NaN is false): long histories are
  // checked on every predict, and a state passes it exactly when check_state passes it.
  const auto in_bounds = [](const AgentState& s, double previous) {
    const bool time_ok = std::abs(s.t) <= L::max_abs_time && s.t > previous;
    const bool state_ok = !s.valid || (std::abs(s.x) <= L::max_abs_coordinate &&
                                       std::abs(s.y) <= L::max_abs_coordinate &&
                                       std::abs(s.yaw) <= L::max_abs_yaw && std::abs(s.vx) <= L::max_speed &&
                                       std::abs(s.vy) <= L::max_speed &&
                                       s.vx * s.vx + s.vy * s.vy <= L::max_speed * L::max_speed);
    return time_ok && state_ok;
  };
  double previous = -INFINITY;
  for (const AgentState& s : a.history) {
    if (in_bounds(s, previous)) {
      previous = s.t;
      continue;
    }
    // This state fails: the same tests again, in order, to name the cause.
    if (!check_value("t", s.t, L::max_abs_time, s.t, cause, detail)) return false;
    if (!(s.t > previous)) {
      cause = InputFault::TimeOrder;
      char buf[96];
      std::snprintf(buf, sizeof buf, "t = %.3f after t = %.3f", s.t, previous);
      detail = buf;
      return false;
    }
    if (!check_state(s, cause, detail)) return false;
    previous = s.t;  // unreachable while in_bounds and the tests above agree
  }
  return true;
}

void check_agents(const std::vector<Agent>& agents, std::vector<Rejection>& out,
                  std::vector<int64_t>& ids_scratch) {
  ids_scratch.clear();
  for (const Agent& a : agents) ids_scratch.push_back(a.id);
  std::sort(ids_scratch.begin(), ids_scratch.end());
  const auto repeated = [&](int64_t id) {
    auto range = std::equal_range(ids_scratch.begin(), ids_scratch.end(), id);
    return range.second - range.first > 1;
  };
  for (const Agent& a : agents) {
    Rejection r;
    r.agent_id = a.id;
    if (repeated(a.id)) {
      r.cause = InputFault::DuplicateId;
      out.push_back(std::move(r));
    } else if (!check_agent(a, r.cause, r.detail)) {
      out.push_back(std::move(r));
    }
  }
}

std::string to_string(const Rejection& r) {
  std::string s = "agent " + std::to_string(r.agent_id) + ": " + to_string(r.cause);
  if (!r.detail.empty()) s += " (" + r.detail + ")";
  return s;
}

}  // namespace gohome
