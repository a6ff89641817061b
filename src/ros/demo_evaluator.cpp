// Demo evaluator: takes the first predictions at or after ~eval_time, collects what the tracker
// reports afterwards as ground truth (tracks moved into the map frame with tf2, independently of
// the predictor), prints ADE/FDE per object, writes a PNG (lanes, histories, heatmap, the K
// trajectories, ground truth) and shuts down, which ends the demo launch (required="true").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <nav_msgs/OccupancyGrid.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <ros/ros.h>
#include <tf2/utils.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "gohome/LaneletMap.h"
#include "gohome/PredictionArray.h"
#include "gohome/TrackedObjectArray.h"
#include "gohome_ros/conversions.hpp"

namespace {

struct Sample {
  double t, x, y;
};

const char* class_name(const gohome::ObjectPrediction& o) {
  return gohome::to_string(gohome_ros::to_core_class_or_unknown(o.classification.value));
}

class DemoEvaluator {
 public:
  DemoEvaluator() : pnh_("~"), listener_(buffer_) {
    pnh_.param("eval_time", eval_time_, 2.0);
    pnh_.param<std::string>("output_png", output_png_, "gohome_demo.png");
    pnh_.param("idle_timeout", idle_timeout_, 5.0);
    pnh_.param<std::string>("weights_note", weights_note_, "");
    map_sub_ = nh_.subscribe("gohome/map", 1, &DemoEvaluator::on_map, this);
    tracks_sub_ = nh_.subscribe("gohome/tracks", 50, &DemoEvaluator::on_tracks, this);
    preds_sub_ = nh_.subscribe("gohome/predictions", 10, &DemoEvaluator::on_predictions, this);
    heatmap_sub_ = nh_.subscribe("heatmap", 10, &DemoEvaluator::on_heatmap, this);
    timer_ = nh_.createWallTimer(ros::WallDuration(0.2), &DemoEvaluator::on_timer, this);
    last_activity_ = ros::WallTime::now();
  }

 private:
  void on_map(const gohome::LaneletMap::ConstPtr& msg) { map_ = msg; }

  void on_tracks(const gohome::TrackedObjectArray::ConstPtr& msg) {
    last_activity_ = ros::WallTime::now();
    if (!map_) return;
    geometry_msgs::TransformStamped tf;
    try {
      tf = buffer_.lookupTransform(map_->header.frame_id, msg->header.frame_id, msg->header.stamp,
                                   ros::Duration(0.5));
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(2.0, "demo_evaluator: %s", e.what());
      return;
    }
    const double t = msg->header.stamp.toSec();
    for (const auto& raw : msg->objects) {
      const auto obj = gohome_ros::transform_object(raw, tf);
      if (!std::isfinite(obj.pose.position.x) || !std::isfinite(obj.pose.position.y)) continue;
      tracks_[obj.id].push_back({t, obj.pose.position.x, obj.pose.position.y});
    }
    latest_t_ = std::max(latest_t_, t);
  }

  void on_predictions(const gohome::PredictionArray::ConstPtr& msg) {
    if (preds_ || msg->header.stamp.toSec() < eval_time_ - 1e-6 || msg->objects.empty()) return;
    preds_ = msg;
    ROS_INFO("demo_evaluator: evaluating the predictions at t=%.2f (%zu objects)",
             msg->header.stamp.toSec(), msg->objects.size());
  }

  void on_heatmap(const nav_msgs::OccupancyGrid::ConstPtr& msg) {
    if (!heatmap_ && preds_ && msg->header.stamp == preds_->header.stamp) heatmap_ = msg;
  }

  void on_timer(const ros::WallTimerEvent&) {
    if (done_) return;
    const bool idle = (ros::WallTime::now() - last_activity_).toSec() > idle_timeout_;
    if (!preds_) {
      if (idle) finish("no predictions at or after t=" + std::to_string(eval_time_) + " arrived");
      return;
    }
    double horizon = 0;
    for (const auto& o : preds_->objects)
      for (const auto& tr : o.trajectories)
        if (!tr.poses.empty()) horizon = std::max(horizon, tr.poses.back().header.stamp.toSec());
    if (latest_t_ >= horizon - 1e-6 || idle) evaluate_and_finish();
  }

  // Ground truth position of `id` at t: exact sample within 1 ms (tracks come at the model rate).
  bool truth_at(int64_t id, double t, double& x, double& y) const {
    auto it = tracks_.find(id);
    if (it == tracks_.end()) return false;
    for (const auto& s : it->second)
      if (std::abs(s.t - t) < 1e-3) { x = s.x; y = s.y; return true; }
    return false;
  }

  void evaluate_and_finish() {
    std::printf("\n%s\n", weights_note_.c_str());
    std::printf("GOHOME demo: predictions at t=%.2f s against the tracks that followed\n",
                preds_->header.stamp.toSec());
    std::printf("%8s %-10s %-8s %6s %9s %9s %9s %9s\n", "object", "class", "source", "steps",
                "minADE", "minFDE", "ADE@top1", "FDE@top1");
    double sum_ade = 0, sum_fde = 0;
    int n = 0;
    for (const auto& o : preds_->objects) {
      double min_ade = INFINITY, min_fde = INFINITY, ade1 = NAN, fde1 = NAN;
      size_t steps = 0;
      for (size_t k = 0; k < o.trajectories.size(); ++k) {
        double sum = 0, last = NAN;
        size_t m = 0;
        for (const auto& ps : o.trajectories[k].poses) {
          double gx, gy;
          if (!truth_at(o.id, ps.header.stamp.toSec(), gx, gy)) continue;
          last = std::hypot(ps.pose.position.x - gx, ps.pose.position.y - gy);
          sum += last;
          ++m;
        }
        if (m == 0) continue;
        steps = m;
        min_ade = std::min(min_ade, sum / m);
        min_fde = std::min(min_fde, last);  // at the last step with ground truth
        if (k == 0) { ade1 = sum / m; fde1 = last; }
      }
      if (steps == 0) {
        std::printf("%8ld %-10s %-8s %6s   (no ground truth after t_now: object left)\n",
                    static_cast<long>(o.id), class_name(o),
                    o.fallback ? "fallback" : "network", "0");
        continue;
      }
      std::printf("%8ld %-10s %-8s %6zu %8.2fm %8.2fm %8.2fm %8.2fm\n", static_cast<long>(o.id),
                  class_name(o), o.fallback ? "fallback" : "network", steps, min_ade,
                  min_fde, ade1, fde1);
      sum_ade += min_ade;
      sum_fde += min_fde;
      ++n;
    }
    if (n > 0)
      std::printf("mean over %d objects: minADE %.2f m, minFDE %.2f m (K=%zu)\n", n, sum_ade / n,
                  sum_fde / n, preds_->objects.front().trajectories.size());
    render();
    finish("");
  }

  // The picture's pixels and its world -> pixel mapping (y up in the world, down in the image).
  struct Canvas {
    cv::Mat img;
    double x0 = 0, y1 = 0, scale = 1;  // px per metre
    cv::Point px(double x, double y) const {
      return cv::Point(static_cast<int>((x - x0) * scale), static_cast<int>((y1 - y) * scale));
    }
    void polyline(const std::vector<geometry_msgs::Point>& pts, const cv::Scalar& c, int w) {
      std::vector<cv::Point> q;
      for (const auto& p : pts) q.push_back(px(p.x, p.y));
      if (q.size() >= 2) cv::polylines(img, q, false, c, w, cv::LINE_AA);
    }
  };

  // World bounds: lanes and every track sample, with a 5 m margin; at most 1400 px a side.
  Canvas make_canvas() const {
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    auto grow = [&](double x, double y) {
      x0 = std::min(x0, x); y0 = std::min(y0, y); x1 = std::max(x1, x); y1 = std::max(y1, y);
    };
    if (map_)
      for (const auto& l : map_->lanelets) {
        for (const auto& p : l.left_bound) grow(p.x, p.y);
        for (const auto& p : l.right_bound) grow(p.x, p.y);
        for (const auto& p : l.centerline) grow(p.x, p.y);
      }
    for (const auto& kv : tracks_)
      for (const auto& s : kv.second) grow(s.x, s.y);
    if (!std::isfinite(x0)) { x0 = y0 = -50; x1 = y1 = 50; }
    x0 -= 5; y0 -= 5; x1 += 5; y1 += 5;
    const int max_side = 1400;
    Canvas c;
    c.x0 = x0;
    c.y1 = y1;
    c.scale = max_side / std::max(x1 - x0, y1 - y0);
    const int width = static_cast<int>((x1 - x0) * c.scale) + 1;
    const int height = static_cast<int>((y1 - y0) * c.scale) + 1;
    c.img = cv::Mat(height, width, CV_8UC3, cv::Scalar(30, 30, 30));
    return c;
  }

  // Each non-zero heatmap cell as a filled, rotated square (the grid is in the target frame).
  void draw_heatmap(Canvas& canvas) const {
    const auto& info = heatmap_->info;
    const double yaw = tf2::getYaw(info.origin.orientation);
    const double c = std::cos(yaw), s = std::sin(yaw), r = info.resolution;
    for (uint32_t row = 0; row < info.height; ++row)
      for (uint32_t col = 0; col < info.width; ++col) {
        const int8_t v = heatmap_->data[row * info.width + col];
        if (v <= 0) continue;
        std::vector<cv::Point> quad;
        for (auto [dx, dy] : {std::pair{0., 0.}, {1., 0.}, {1., 1.}, {0., 1.}}) {
          const double lx = (col + dx) * r, ly = (row + dy) * r;
          quad.push_back(canvas.px(info.origin.position.x + c * lx - s * ly,
                                info.origin.position.y + s * lx + c * ly));
        }
        const double a = v / 100.0;
        cv::fillConvexPoly(canvas.img, quad, cv::Scalar(40, 40 + 180 * a, 80 + 175 * a), cv::LINE_AA);
      }
  }

  // Histories (up to t_now) white, ground-truth futures green.
  void draw_tracks(Canvas& c, double t_now) const {
    for (const auto& kv : tracks_) {
      std::vector<cv::Point> hist, fut;
      for (const auto& s : kv.second) (s.t <= t_now + 1e-6 ? hist : fut).push_back(c.px(s.x, s.y));
      if (hist.size() >= 2) cv::polylines(c.img, hist, false, cv::Scalar(230, 230, 230), 2, cv::LINE_AA);
      if (fut.size() >= 2) cv::polylines(c.img, fut, false, cv::Scalar(60, 200, 60), 2, cv::LINE_AA);
      if (!hist.empty()) cv::circle(c.img, hist.back(), 4, cv::Scalar(255, 255, 255), -1, cv::LINE_AA);
    }
  }

  // The K modes of each object, red for the likeliest to blue, least likely drawn first.
  void draw_predictions(Canvas& c) const {
    for (const auto& o : preds_->objects) {
      double pmax = 0;
      for (const auto& tr : o.trajectories) pmax = std::max(pmax, tr.probability);
      for (auto it = o.trajectories.rbegin(); it != o.trajectories.rend(); ++it) {
        std::vector<cv::Point> q;
        for (const auto& ps : it->poses) q.push_back(c.px(ps.pose.position.x, ps.pose.position.y));
        const double rel = pmax > 0 ? it->probability / pmax : 0;
        const cv::Scalar color(255 * (1 - rel), 60, 255 * rel);  // BGR
        if (q.size() >= 2) cv::polylines(c.img, q, false, color, 2, cv::LINE_AA);
        if (!q.empty()) cv::circle(c.img, q.back(), 3, color, -1, cv::LINE_AA);
      }
    }
  }

  void render() {
    Canvas c = make_canvas();
    if (map_)
      for (const auto& l : map_->lanelets) {
        c.polyline(l.left_bound, cv::Scalar(110, 110, 110), 1);
        c.polyline(l.right_bound, cv::Scalar(110, 110, 110), 1);
        c.polyline(l.centerline, cv::Scalar(70, 70, 70), 1);
      }
    if (heatmap_) draw_heatmap(c);
    const double t_now = preds_->header.stamp.toSec();
    draw_tracks(c, t_now);
    draw_predictions(c);
    cv::putText(c.img, "gohome demo t=" + std::to_string(t_now).substr(0, 5) + "s  " + weights_note_,
                cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
    cv::putText(c.img, "white: history  green: ground truth  red->blue: K predictions by probability",
                cv::Point(10, 48), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(200, 200, 200), 1,
                cv::LINE_AA);
    if (cv::imwrite(output_png_, c.img))
      std::printf("wrote %s (%dx%d)\n", output_png_.c_str(), c.img.cols, c.img.rows);
    else
      std::printf("could not write %s\n", output_png_.c_str());
  }

  void finish(const std::string& failure) {
    done_ = true;
    if (!failure.empty()) {
      ROS_ERROR("demo_evaluator: %s", failure.c_str());
      exit_code_ = 1;
    }
    std::fflush(stdout);
    ros::shutdown();
  }

 public:
  int exit_code_ = 0;

 private:
  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer buffer_;
  tf2_ros::TransformListener listener_;
  double eval_time_ = 2, idle_timeout_ = 5;
  std::string output_png_, weights_note_;
  ros::Subscriber map_sub_, tracks_sub_, preds_sub_, heatmap_sub_;
  ros::WallTimer timer_;
  ros::WallTime last_activity_;
  gohome::LaneletMap::ConstPtr map_;
  gohome::PredictionArray::ConstPtr preds_;
  nav_msgs::OccupancyGrid::ConstPtr heatmap_;
  std::map<int64_t, std::vector<Sample>> tracks_;
  double latest_t_ = -INFINITY;
  bool done_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
      std::printf(
          "demo_evaluator: scores the first predictions at or after ~eval_time against the tracks\n"
          "that follow, prints ADE/FDE per object, writes ~output_png, then shuts the launch down.\n"
          "Started by launch/demo.launch (make demo); parameters ~eval_time, ~output_png,\n"
          "~weights_note; topics predictions, tracks, map, heatmap (docs/ros.md).\n");
      return 0;
    }
  ros::init(argc, argv, "demo_evaluator");
  DemoEvaluator evaluator;
  ros::spin();
  return evaluator.exit_code_;
}
