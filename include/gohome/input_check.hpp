#pragma once
// What the core accepts from outside, and the one check every input path applies to agents:
// the Predictor, the Python bindings (CLI, Python API), and the ROS and LCM hosts.
#include <cstdint>
#include <string>
#include <vector>

#include "gohome/scene.hpp"

namespace gohome {

// Bounds beyond which a value is taken as a fault of the source, not as traffic.
struct InputLimits {
  static constexpr double max_abs_coordinate = 1e7;  // m: room for UTM northings
  static constexpr double max_speed = 100;           // m/s, 360 km/h
  static constexpr double max_abs_yaw = 1e3;         // rad: unwrapped headings are fine, 1e30 is not
  static constexpr double max_abs_time = 1e10;       // s: Unix time to the year 2286
  static constexpr double max_length = 50;           // m: road trains
  static constexpr double max_width = 10;            // m
};

// Why an agent was left out: a fixed cause, so that hosts can count and log once per cause, and
// a detail that names the value and the time.
enum class InputFault : int {
  NonFinite = 0,    // NaN or infinite value
  OutOfBounds,      // finite, beyond InputLimits
  TimeOrder,        // history times not strictly increasing
  DuplicateId,      // two agents share an id
  BadSize,          // length or width negative, non-finite or beyond InputLimits
  NoStateNow,       // a target without a valid state at t_now
};
inline constexpr int kNumInputFaults = 6;
const char* to_string(InputFault f);

struct Rejection {
  int64_t agent_id = 0;
  InputFault cause = InputFault::NonFinite;
  std::string detail;
};

// One history state; valid == false states are not checked (they carry no data).
// Returns false and fills cause and detail on the first bad field.
bool check_state(const AgentState& s, InputFault& cause, std::string& detail);
// Length and width: finite, >= 0 (0 = unknown) and within InputLimits.
bool check_size(double length, double width, InputFault& cause, std::string& detail);
// Size, history order (strictly increasing t over all states) and every valid state.
bool check_agent(const Agent& a, InputFault& cause, std::string& detail);

// Appends one Rejection per bad agent, in agent order. Every agent whose id appears more than once
// is rejected: which of them is meant cannot be told. ids_scratch is a reused buffer, so that a
// clean scene costs no allocation after the first call.
void check_agents(const std::vector<Agent>& agents, std::vector<Rejection>& out,
                  std::vector<int64_t>& ids_scratch);

// "agent 7: non-finite value (x = nan at t = 1.200)"
std::string to_string(const Rejection& r);

}  // namespace gohome
