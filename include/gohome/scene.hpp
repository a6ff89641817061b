#pragma once
// The scene model: what the core is given. World frame, metres, seconds, radians.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace gohome {

using Vec2 = Eigen::Vector2d;
using Polyline = std::vector<Vec2>;

inline constexpr double kPi = 3.14159265358979323846;

struct Lanelet {
  int64_t id = 0;
  Polyline centerline;               // direction of travel; may be empty if both bounds are given
  Polyline left_bound, right_bound;  // optional; used for width, containment and missing centerlines
  double width = std::numeric_limits<double>::quiet_NaN();  // used when bounds are absent
  std::vector<int64_t> predecessors, successors;
  std::vector<int64_t> left_neighbors, right_neighbors;  // same direction of travel
};

enum class AgentClass : int { Unknown = 0, Vehicle, Pedestrian, Cyclist, Motorcycle, Bus, Truck };
const char* to_string(AgentClass c);
AgentClass agent_class_from_string(const std::string& s);  // unknown strings -> Unknown

struct AgentState {
  double t = 0;      // seconds
  double x = 0, y = 0, yaw = 0;
  double vx = 0, vy = 0;  // world frame velocity
  bool valid = true;
};

struct Agent {
  int64_t id = 0;
  AgentClass cls = AgentClass::Vehicle;
  double length = 4.5, width = 1.8;
  std::vector<AgentState> history;  // sorted by t, ascending
};

struct Scene {
  std::vector<Lanelet> lanelets;
  std::vector<Agent> agents;
  double current_time = 0;  // the time predictions start from
};

// A rigid 2D pose: the target frame expressed in the world frame.
struct Pose2 {
  double x = 0, y = 0, yaw = 0;
  Vec2 to_local(const Vec2& world) const;
  Vec2 to_world(const Vec2& local) const;
};

}  // namespace gohome
