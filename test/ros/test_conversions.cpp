// Unit tests of the ROS-side helpers: track history bookkeeping and message conversions.
// Expected values are worked out by hand in each test.
#include <cmath>

#include <gtest/gtest.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2/utils.h>

#include "gohome_ros/conversions.hpp"
#include "gohome_ros/track_history.hpp"

using gohome_ros::TrackHistory;

namespace {
gohome::AgentState state_at(double t, double x) {
  gohome::AgentState s;
  s.t = t;
  s.x = x;
  return s;
}
geometry_msgs::Quaternion yaw_q(double yaw) {
  tf2::Quaternion q;
  q.setRPY(0, 0, yaw);
  geometry_msgs::Quaternion m;
  m.x = q.x(); m.y = q.y(); m.z = q.z(); m.w = q.w();
  return m;
}
}  // namespace

TEST(TrackHistory, KeepsOneStateBeforeTheWindow) {
  TrackHistory h(1.0, 5.0);
  for (int i = 0; i <= 30; ++i) {  // 3 s at 10 Hz
    h.begin(i * 0.1);
    h.add(7, gohome::AgentClass::Vehicle, 4, 2, state_at(i * 0.1, i));
  }
  const auto* a = h.find(7);
  ASSERT_NE(a, nullptr);
  // Window [2.0, 3.0] plus the state at 1.9 for interpolation at its start.
  ASSERT_EQ(a->history.size(), 12u);
  EXPECT_NEAR(a->history.front().t, 1.9, 1e-9);
  EXPECT_NEAR(a->history.back().t, 3.0, 1e-9);
}

TEST(TrackHistory, EvictsTracksNotSeen) {
  TrackHistory h(1.0, 0.5);
  h.begin(0.0);
  h.add(1, gohome::AgentClass::Vehicle, 4, 2, state_at(0.0, 0));
  h.add(2, gohome::AgentClass::Vehicle, 4, 2, state_at(0.0, 0));
  h.begin(0.5);  // 0.5 s unseen: not yet older than the timeout
  h.add(2, gohome::AgentClass::Vehicle, 4, 2, state_at(0.5, 1));
  EXPECT_TRUE(h.has(1));
  h.begin(0.6);
  EXPECT_FALSE(h.has(1));
  EXPECT_TRUE(h.has(2));
}

TEST(TrackHistory, TimeGoingBackwardsClears) {
  TrackHistory h(1.0, 5.0);
  EXPECT_EQ(h.begin(10.0), TrackHistory::Update::Ok);
  h.add(1, gohome::AgentClass::Vehicle, 4, 2, state_at(10.0, 0));
  EXPECT_EQ(h.begin(10.0), TrackHistory::Update::Ok);  // same stamp again is not backwards
  EXPECT_EQ(h.begin(3.0), TrackHistory::Update::TimeWentBackwards);
  EXPECT_EQ(h.size(), 0u);
  EXPECT_EQ(h.last_time(), 3.0);
}

TEST(TrackHistory, AgentsSortedById) {
  TrackHistory h(1.0, 5.0);
  h.begin(0.0);
  for (int id : {5, 3, 9}) h.add(id, gohome::AgentClass::Vehicle, 4, 2, state_at(0.0, id));
  const auto& agents = h.agents();
  ASSERT_EQ(agents.size(), 3u);
  EXPECT_EQ(agents[0].id, 3);
  EXPECT_EQ(agents[1].id, 5);
  EXPECT_EQ(agents[2].id, 9);
  EXPECT_EQ(agents[2].history.front().x, 9);
}

TEST(Conversions, TransformObjectRotatesPoseAndVelocity) {
  gohome::TrackedObject obj;
  obj.id = 4;
  obj.pose.position.x = 1;
  obj.pose.orientation = yaw_q(0.0);
  obj.twist.linear.x = 2;
  geometry_msgs::TransformStamped tf;  // map <- odom: translate (10, 20), rotate +90 deg
  tf.transform.translation.x = 10;
  tf.transform.translation.y = 20;
  tf.transform.rotation = yaw_q(M_PI / 2);
  const auto out = gohome_ros::transform_object(obj, tf);
  EXPECT_NEAR(out.pose.position.x, 10, 1e-9);  // (1,0) rotated -> (0,1), + (10,20)
  EXPECT_NEAR(out.pose.position.y, 21, 1e-9);
  EXPECT_NEAR(tf2::getYaw(out.pose.orientation), M_PI / 2, 1e-9);
  EXPECT_NEAR(out.twist.linear.x, 0, 1e-9);  // velocity rotated, not translated
  EXPECT_NEAR(out.twist.linear.y, 2, 1e-9);
}

TEST(Conversions, NonFiniteObjectIsRejectedByName) {
  gohome::TrackedObject obj;
  obj.id = 42;
  obj.pose.orientation.w = 1;
  obj.pose.position.x = std::nan("");
  gohome::AgentState s;
  const auto why = gohome_ros::to_core_state(obj, 1.0, s);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->message.find("object 42"), std::string::npos);
  EXPECT_NE(why->message.find("position"), std::string::npos);
  EXPECT_EQ(why->cause, gohome::to_string(gohome::InputFault::NonFinite));
  obj.pose.position.x = 3;
  obj.pose.orientation = yaw_q(0.5);
  obj.twist.linear.y = 1.5;
  ASSERT_FALSE(gohome_ros::to_core_state(obj, 1.0, s).has_value());
  EXPECT_EQ(s.x, 3);
  EXPECT_NEAR(s.yaw, 0.5, 1e-9);
  EXPECT_EQ(s.vy, 1.5);
  EXPECT_EQ(s.t, 1.0);
}

TEST(Conversions, ObjectsFailTheCoresInputBounds) {
  // The same bounds as every other input path (gohome/input_check.hpp), with the value named.
  struct Case {
    const char* what;
    void (*apply)(gohome::TrackedObject&);
    gohome::InputFault cause;
    const char* detail;
  };
  const Case cases[] = {
      {"huge x", [](gohome::TrackedObject& o) { o.pose.position.x = 1e30; }, gohome::InputFault::OutOfBounds, "x = 1e+30"},
      {"fast", [](gohome::TrackedObject& o) { o.twist.linear.x = 300; }, gohome::InputFault::OutOfBounds, "vx = 300"},
      {"nan vy", [](gohome::TrackedObject& o) { o.twist.linear.y = std::nan(""); }, gohome::InputFault::NonFinite, "vy = nan"},
      {"long", [](gohome::TrackedObject& o) { o.dimensions.x = 80; }, gohome::InputFault::BadSize, "length = 80"},
      {"negative width", [](gohome::TrackedObject& o) { o.dimensions.y = -2; }, gohome::InputFault::BadSize, "width = -2"},
  };
  for (const Case& c : cases) {
    gohome::TrackedObject obj;
    obj.id = 7;
    obj.pose.orientation.w = 1;
    obj.dimensions.x = 4.5;
    obj.dimensions.y = 1.8;
    c.apply(obj);
    gohome::AgentState s;
    const auto fault = gohome_ros::to_core_state(obj, 1.0, s);
    ASSERT_TRUE(fault.has_value()) << c.what;
    EXPECT_EQ(fault->cause, gohome::to_string(c.cause)) << c.what;
    EXPECT_NE(fault->message.find("object 7"), std::string::npos) << fault->message;
    EXPECT_NE(fault->message.find(c.detail), std::string::npos) << fault->message;
  }
  gohome::TrackedObject ok;
  ok.pose.orientation.w = 1;
  ok.pose.position.x = 5e6;  // UTM-sized
  ok.dimensions.x = 0;       // unknown size
  gohome::AgentState s;
  EXPECT_FALSE(gohome_ros::to_core_state(ok, 1.0, s).has_value());
}

TEST(Conversions, MarkersAreStablePerObjectAndModeAndExpire) {
  auto message = [](std::vector<int64_t> ids) {
    gohome::PredictionArray a;
    a.header.frame_id = "map";
    for (int64_t id : ids) {
      gohome::ObjectPrediction o;
      o.id = id;
      o.fallback = id == 9000000000LL;
      for (double p : {0.6, 0.3, 0.1}) {
        gohome::PredictedTrajectory t;
        t.probability = p;
        t.poses.resize(2);
        o.trajectories.push_back(t);
      }
      a.objects.push_back(o);
    }
    return a;
  };
  const auto first = gohome_ros::to_markers(message({4, 9000000000LL}), 0.5);
  const auto later = gohome_ros::to_markers(message({9000000000LL, 17, 4}), 0.5);
  ASSERT_EQ(first.markers.front().action, visualization_msgs::Marker::DELETEALL);
  auto key = [](const visualization_msgs::MarkerArray& a, int64_t id, int mode) {
    for (const auto& m : a.markers)
      if (m.ns == "gohome/" + std::to_string(id) && m.id == mode) return &m;
    return static_cast<const visualization_msgs::Marker*>(nullptr);
  };
  for (int64_t id : {4LL, 9000000000LL})
    for (int mode = 0; mode < 3; ++mode) {
      const auto* a = key(first, id, mode);
      const auto* b = key(later, id, mode);
      ASSERT_TRUE(a && b) << id << " " << mode;  // the same (ns, id) whatever the order and company
      EXPECT_EQ(a->color.r, b->color.r);
      EXPECT_DOUBLE_EQ(a->lifetime.toSec(), 0.5);
    }
  EXPECT_EQ(key(first, 4, 0)->color.r, 1.0f);                 // most likely mode: red
  EXPECT_FLOAT_EQ(key(first, 9000000000LL, 0)->color.g, 0.6f);  // fallback: grey
}

TEST(Conversions, PredictionStampsYawAndLcmMirror) {
  gohome::Prediction p;
  p.agent_id = 11;
  p.frame = {0, 0, 0};
  gohome::Trajectory tr;
  tr.points.resize(3, 2);
  tr.points << 1, 0, 1, 1, 1, 1;  // east, then north, then standing
  tr.probability = 1.0;
  p.modes.push_back(tr);
  gohome::PredictionArray msg;
  gohome_ros::to_msg({p}, 0.1, ros::Time(5.0), "map", [](int64_t) { return gohome::AgentClass::Vehicle; }, msg);
  msg.header.seq = 3;
  ASSERT_EQ(msg.objects.size(), 1u);
  const auto& poses = msg.objects[0].trajectories[0].poses;
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_NEAR(poses[0].header.stamp.toSec(), 5.1, 1e-9);
  EXPECT_NEAR(poses[2].header.stamp.toSec(), 5.3, 1e-9);
  EXPECT_NEAR(tf2::getYaw(poses[0].pose.orientation), 0, 1e-9);
  EXPECT_NEAR(tf2::getYaw(poses[1].pose.orientation), M_PI / 2, 1e-9);
  EXPECT_NEAR(tf2::getYaw(poses[2].pose.orientation), M_PI / 2, 1e-9);  // standing keeps yaw

  const auto lcm = gohome_ros::to_lcm(msg);
  EXPECT_EQ(lcm.utime, 5000000);
  EXPECT_EQ(lcm.seq, 3);
  EXPECT_EQ(lcm.frame_id, "map");
  ASSERT_EQ(lcm.num_objects, 1);
  EXPECT_EQ(lcm.objects[0].id, 11);
  EXPECT_EQ(lcm.objects[0].classification, "vehicle");
  ASSERT_EQ(lcm.objects[0].trajectories[0].num_poses, 3);
  EXPECT_EQ(lcm.objects[0].trajectories[0].utime[1], 5200000);
  EXPECT_DOUBLE_EQ(lcm.objects[0].trajectories[0].y[1], 1.0);
  EXPECT_NEAR(lcm.objects[0].trajectories[0].yaw[1], M_PI / 2, 1e-9);
}

TEST(Conversions, MapMessageToCoreLanelets) {
  gohome::LaneletMap m;
  m.lanelets.resize(1);
  m.lanelets[0].id = 8;
  geometry_msgs::Point a, b;
  a.x = 1; a.y = 2; a.z = 9; b.x = 3; b.y = 4;
  m.lanelets[0].centerline = {a, b};
  m.lanelets[0].width = 3.5;
  m.lanelets[0].successors = {9};
  const auto core = gohome_ros::to_core(m);
  ASSERT_EQ(core.size(), 1u);
  EXPECT_EQ(core[0].id, 8);
  ASSERT_EQ(core[0].centerline.size(), 2u);
  EXPECT_EQ(core[0].centerline[1].x(), 3);
  EXPECT_EQ(core[0].centerline[0].y(), 2);
  EXPECT_TRUE(core[0].left_bound.empty());
  EXPECT_EQ(core[0].width, 3.5);
  EXPECT_EQ(core[0].successors, std::vector<int64_t>{9});
}

TEST(Conversions, ObjectClassValuesAreTheCoreClasses) {
  for (int v = 0; v <= gohome::ObjectClass::TRUCK; ++v) {
    const auto cls = gohome_ros::to_core_class(static_cast<uint8_t>(v));
    ASSERT_TRUE(cls.has_value()) << v;
    EXPECT_EQ(gohome_ros::to_msg_class(*cls).value, v);
  }
  EXPECT_EQ(gohome_ros::to_core_class(gohome::ObjectClass::PEDESTRIAN), gohome::AgentClass::Pedestrian);
  EXPECT_FALSE(gohome_ros::to_core_class(gohome::ObjectClass::TRUCK + 1).has_value());
  EXPECT_FALSE(gohome_ros::to_core_class(255).has_value());
}

TEST(Conversions, UuidAndObjectIdRoundTrip) {
  gohome_ros::Uuid u{};
  for (size_t i = 0; i < 16; ++i) u[i] = static_cast<uint8_t>(0xf0 + i);
  const int64_t id = gohome_ros::object_id_from_uuid(u);
  EXPECT_EQ(static_cast<uint64_t>(id), 0xf7f6f5f4f3f2f1f0ull);  // bytes 0-7, little-endian
  for (int64_t v : {int64_t{0}, int64_t{42}, int64_t{-3}, int64_t{9000000000LL}}) {
    const auto back = gohome_ros::uuid_from_object_id(v);
    EXPECT_EQ(gohome_ros::object_id_from_uuid(back), v);
    for (size_t i = 8; i < 16; ++i) EXPECT_EQ(back[i], 0);
  }
}

TEST(Conversions, AutowareClassesMapBothWays) {
  using L = gohome::AutowareObjectClassification;
  auto one = [](uint8_t label, float p) { L l; l.label = label; l.probability = p; return l; };
  EXPECT_EQ(gohome_ros::core_class_from_autoware({one(L::CAR, 1)}), gohome::AgentClass::Vehicle);
  EXPECT_EQ(gohome_ros::core_class_from_autoware({one(L::TRAILER, 1)}), gohome::AgentClass::Truck);
  EXPECT_EQ(gohome_ros::core_class_from_autoware({one(L::BICYCLE, 1)}), gohome::AgentClass::Cyclist);
  EXPECT_EQ(gohome_ros::core_class_from_autoware({}), gohome::AgentClass::Unknown);
  EXPECT_EQ(gohome_ros::core_class_from_autoware({one(11, 1)}), gohome::AgentClass::Unknown);
  // The most probable label decides, wherever it is in the list.
  EXPECT_EQ(gohome_ros::core_class_from_autoware({one(L::CAR, 0.3f), one(L::PEDESTRIAN, 0.6f), one(L::BUS, 0.1f)}),
            gohome::AgentClass::Pedestrian);
  for (auto c : {gohome::AgentClass::Vehicle, gohome::AgentClass::Pedestrian, gohome::AgentClass::Cyclist,
                 gohome::AgentClass::Motorcycle, gohome::AgentClass::Bus, gohome::AgentClass::Truck})
    EXPECT_EQ(gohome_ros::core_class_from_autoware({one(gohome_ros::autoware_label(c), 1)}), c);
}

TEST(Conversions, AutowareTracksInAndPredictionsOut) {
  gohome::AutowareTrackedObjects in;
  in.header.frame_id = "map";
  in.header.stamp = ros::Time(7.0);
  in.objects.resize(1);
  auto& a = in.objects[0];
  for (size_t i = 0; i < 16; ++i) a.object_id[i] = static_cast<uint8_t>(i + 1);
  a.classification.push_back([] { gohome::AutowareObjectClassification l; l.label = l.BUS; l.probability = 1; return l; }());
  a.kinematics.pose_with_covariance.pose.position.x = 3;
  a.kinematics.pose_with_covariance.pose.orientation = yaw_q(M_PI / 2);  // heading north
  a.kinematics.twist_with_covariance.twist.linear.x = 5;                 // forward, object frame
  a.shape.dimensions.x = 12;
  a.shape.dimensions.y = 2.5;
  std::unordered_map<int64_t, gohome_ros::Uuid> uuids;
  const gohome::TrackedObjectArray tracks = gohome_ros::from_autoware(in, uuids);
  ASSERT_EQ(tracks.objects.size(), 1u);
  const auto& o = tracks.objects[0];
  EXPECT_EQ(tracks.header.frame_id, "map");
  EXPECT_EQ(tracks.header.stamp, ros::Time(7.0));
  EXPECT_EQ(o.id, gohome_ros::object_id_from_uuid(a.object_id));
  EXPECT_EQ(o.classification.value, gohome::ObjectClass::BUS);
  EXPECT_NEAR(o.twist.linear.x, 0, 1e-9);  // forward at yaw 90 deg is +y in the header frame
  EXPECT_NEAR(o.twist.linear.y, 5, 1e-9);
  EXPECT_DOUBLE_EQ(o.dimensions.x, 12);
  EXPECT_EQ(uuids.at(o.id), a.object_id);

  // Predictions of that object and of one without a UUID.
  gohome::PredictionArray preds;
  preds.header = in.header;
  for (int64_t id : {o.id, int64_t{99}}) {
    gohome::ObjectPrediction p;
    p.id = id;
    p.classification = gohome_ros::to_msg_class(gohome::AgentClass::Bus);
    p.trajectories.resize(2);
    for (size_t k = 0; k < 2; ++k) {
      p.trajectories[k].probability = k == 0 ? 0.7 : 0.3;
      p.trajectories[k].poses.resize(3);
      for (size_t i = 0; i < 3; ++i) p.trajectories[k].poses[i].pose.position.y = static_cast<double>(i + k);
    }
    preds.objects.push_back(p);
  }
  std::unordered_map<int64_t, gohome::TrackedObject> objects{{o.id, o}};
  const auto out = gohome_ros::to_autoware(preds, 0.1, objects, uuids);
  ASSERT_EQ(out.objects.size(), 2u);
  EXPECT_EQ(out.header.frame_id, "map");
  const auto& p0 = out.objects[0];
  EXPECT_EQ(p0.object_id, a.object_id);  // the UUID that came in goes out
  ASSERT_EQ(p0.classification.size(), 1u);
  EXPECT_EQ(p0.classification[0].label, gohome::AutowareObjectClassification::BUS);
  EXPECT_NEAR(p0.kinematics.initial_twist_with_covariance.twist.linear.x, 5, 1e-9);  // object frame again
  EXPECT_NEAR(p0.kinematics.initial_twist_with_covariance.twist.linear.y, 0, 1e-9);
  EXPECT_DOUBLE_EQ(p0.kinematics.initial_pose_with_covariance.pose.position.x, 3);
  EXPECT_DOUBLE_EQ(p0.shape.dimensions.y, 2.5);
  ASSERT_EQ(p0.kinematics.predicted_paths.size(), 2u);
  EXPECT_FLOAT_EQ(p0.kinematics.predicted_paths[1].confidence, 0.3f);
  EXPECT_NEAR(p0.kinematics.predicted_paths[0].time_step.toSec(), 0.1, 1e-9);
  ASSERT_EQ(p0.kinematics.predicted_paths[1].path.size(), 3u);
  EXPECT_DOUBLE_EQ(p0.kinematics.predicted_paths[1].path[2].position.y, 3.0);
  EXPECT_EQ(gohome_ros::object_id_from_uuid(out.objects[1].object_id), 99);
}

TEST(Conversions, MapMarkersDrawBoundsAndCenterlinesAndSkipNaN) {
  gohome::LaneletMap m;
  m.header.frame_id = "map";
  m.lanelets.resize(1);
  auto pt = [](double x, double y) { geometry_msgs::Point p; p.x = x; p.y = y; p.z = 5; return p; };
  m.lanelets[0].left_bound = {pt(0, 1), pt(10, 1), pt(20, 1)};
  m.lanelets[0].right_bound = {pt(0, -1), pt(20, -1)};
  m.lanelets[0].centerline = {pt(0, 0), pt(10, 0), pt(std::nan(""), 0), pt(30, 0)};
  const auto arr = gohome_ros::to_map_markers(m);
  ASSERT_EQ(arr.markers.size(), 2u);
  const auto& bounds = arr.markers[0];
  EXPECT_EQ(bounds.header.frame_id, "map");
  EXPECT_EQ(bounds.type, visualization_msgs::Marker::LINE_LIST);
  EXPECT_EQ(bounds.points.size(), 6u);  // 2 + 1 segments, two points each
  EXPECT_DOUBLE_EQ(bounds.points[0].z, 0.0);
  EXPECT_EQ(bounds.lifetime, ros::Duration(0));
  EXPECT_EQ(arr.markers[1].points.size(), 2u);  // the segments touching the NaN point are left out
  EXPECT_NE(bounds.id, arr.markers[1].id);
}
