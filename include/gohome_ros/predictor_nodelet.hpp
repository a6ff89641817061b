#pragma once
// The predictor nodelet: messages in, core calls, messages out. It holds no prediction math;
// every number it publishes comes from gohome::Predictor.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "gohome/AutowareTrackedObjects.h"
#include "gohome/LaneletMap.h"
#include "gohome/PredictionArray.h"
#include "gohome/TrackedObjectArray.h"
#include "gohome/predictor.hpp"
#include "gohome_ros/conversions.hpp"
#include "gohome_ros/track_history.hpp"

namespace gohome_ros {

class LcmMirror;

class PredictorNodelet : public nodelet::Nodelet {
 public:
  PredictorNodelet();
  ~PredictorNodelet() override;

 private:
  // Topic names and the other settings that are only needed while the nodelet connects.
  struct Topics {
    std::string input_format, map, tracks, predictions, markers, map_markers, heatmap,
        processing_time, latency, autoware_predictions, lcm_url, lcm_channel;
    bool lcm_enabled = false;
    int queue_size = 1;
  };
  // Start-up in four steps; any bad parameter or model file stops the nodelet with the reason.
  void onInit() override;
  Topics read_parameters(const ros::NodeHandle& pnh);
  void load_models(const ros::NodeHandle& pnh);  // needs track_timeout_ (read_parameters)
  void connect(ros::NodeHandle& nh, const Topics& topics);
  void start_diagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh);
  void on_map(const gohome::LaneletMap::ConstPtr& msg);
  // Tracks wait here, without blocking the callback thread or holding mutex_, until the
  // map <- sensor transform at their stamp is known (then on_tracks) or tf_timeout passes
  // (then they are dropped, with a throttled warning).
  void on_tracks_received(const gohome::TrackedObjectArray::ConstPtr& msg);
  // ~input_format autoware: converted (from_autoware), then as on_tracks_received.
  void on_autoware_tracks(const gohome::AutowareTrackedObjects::ConstPtr& msg);
  void on_tf_retry(const ros::WallTimerEvent&);
  void release_transformable();  // holds mutex_
  // received: the wall time on_tracks_received took it, for the latency figures.
  void on_tracks(const gohome::TrackedObjectArray::ConstPtr& msg, ros::WallTime received);  // holds mutex_
  void on_timer(const ros::TimerEvent&);
  // Predictions run on their own thread, so that the callbacks only store tracks: every tracks
  // message reaches the histories however long a prediction takes (a history with holes is not
  // what the model was trained on), and a prediction always starts from the newest message.
  // Messages that arrive while one runs are in the histories; only the newest is predicted.
  void request_prediction();  // holds mutex_
  void prediction_loop();     // the prediction thread
  bool take_snapshot();       // holds mutex_ and predict_mutex_; false: nothing to predict
  void predict_and_publish();  // snapshot_'s targets at its time; holds predict_mutex_ only
  // snapshot_.targets split over predictor_ and helpers_ (~threads), in their order.
  std::vector<gohome::Prediction> predict_targets(double t_now);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);
  // Logs once per cause and then at most every warn_throttle_ seconds (per cause, not per site).
  void warn_once(const std::string& cause, const std::string& text);
  // Counts a rejected input under `cause` (for /diagnostics) and logs it through warn_once.
  void reject(const std::string& cause, const std::string& text);

  // Parameters (config/predictor.yaml declares each, with its default and meaning).
  std::string map_frame_param_;
  std::unordered_set<int> predict_classes_;  // gohome::AgentClass values
  double predict_rate_ = 0, warn_throttle_ = 0, track_timeout_ = 0, tf_timeout_ = 0;
  size_t tf_queue_size_ = 1;
  double diagnostic_period_ = 1, fallback_warn_share_ = 0.5, latency_warn_ms_ = 100, marker_lifetime_ = 1;
  bool publish_markers_ = true, publish_heatmap_ = false;
  int64_t heatmap_object_id_ = -1;
  gohome::PredictOptions options_;
  std::string model_file_, model_config_hash_;

  // Lock order: predict_mutex_ before mutex_. mutex_ guards what the callbacks touch (histories,
  // counters, map state); predict_mutex_ the Predictors and snapshot_ (prediction thread, on_map).
  std::mutex mutex_, predict_mutex_;
  std::condition_variable wake_;  // with mutex_: want_prediction_ or stopping_ set
  std::thread prediction_thread_;
  bool want_prediction_ = false, stopping_ = false;
  struct Snapshot {  // what one prediction reads, copied from the callbacks' state (buffers reused)
    std::vector<gohome::Agent> agents;
    std::vector<int64_t> targets;
    std::unordered_map<int64_t, gohome::AgentClass> classification;
    std::unordered_map<int64_t, gohome::TrackedObject> objects_in_map;
    std::unordered_map<int64_t, Uuid> uuids;
    ros::Time stamp;
    ros::WallTime received;  // when the newest tracks message in it came in
    double t_now = 0;
  } snapshot_;
  uint64_t used_since_prediction_ = 0;  // tracks messages stored since the last snapshot
  std::unique_ptr<gohome::Predictor> predictor_;
  std::vector<std::unique_ptr<gohome::Predictor>> helpers_;  // ~threads - 1 more, same weights and map
  std::vector<std::vector<gohome::Rejection>> helper_rejected_;
  std::unique_ptr<TrackHistory> history_;
  std::unique_ptr<LcmMirror> lcm_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  struct WaitingTracks {
    gohome::TrackedObjectArray::ConstPtr msg;
    ros::WallTime received, give_up;
  };
  std::deque<WaitingTracks> waiting_;  // for their transform, in arrival order
  ros::WallTimer tf_retry_timer_;
  bool have_map_ = false;
  std::string map_frame_, map_source_;
  size_t map_lanelets_ = 0, map_pieces_ = 0;
  std::vector<int64_t> current_targets_;          // predicted at the last tracks message
  std::unordered_map<int64_t, gohome::AgentClass> classification_;  // of the last tracks message
  // Autoware output: the last tracks message's objects in the map frame, and the UUIDs that
  // Autoware input came with (by object id).
  bool autoware_output_ = false;
  std::unordered_map<int64_t, gohome::TrackedObject> objects_in_map_;
  std::unordered_map<int64_t, Uuid> uuids_;
  std::unordered_map<int64_t, int> seen_in_message_;  // object id -> count, reused per message
  std::vector<gohome::Rejection> rejected_;       // of the last prediction, reused
  ros::Time last_stamp_;                           // of the last tracks message used
  ros::WallTime last_received_;                    // when that message came in
  uint32_t seq_ = 0;
  std::unordered_map<std::string, ros::WallTime> last_warning_;

  // For /diagnostics: totals since start, and the totals at the last report (for rates and shares).
  struct Counters {
    uint64_t tracks_received = 0, tracks_used = 0, predictions = 0, targets = 0, fallbacks = 0;
    uint64_t superseded = 0;  // tracks messages stored but not predicted: a newer one came first
    std::map<std::string, uint64_t> rejected;  // by cause
  };
  Counters counters_, reported_;
  ros::WallTime reported_at_;
  // Rings of the last kLatencyWindow prediction cycles: the cycle's own time (processing), and
  // from its tracks message received to its predictions published (latency).
  std::vector<double> processing_ms_, latency_ms_;
  size_t ring_next_ = 0;
  static constexpr size_t kLatencyWindow = 200;
  std::unique_ptr<diagnostic_updater::Updater> diagnostics_;

  ros::Subscriber map_sub_, tracks_sub_;
  ros::Publisher predictions_pub_, markers_pub_, map_markers_pub_, heatmap_pub_, time_pub_, latency_pub_,
      autoware_pub_;
  ros::Timer timer_, diagnostics_timer_;
};

}  // namespace gohome_ros
