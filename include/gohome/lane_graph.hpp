#pragma once
// The map, pre-processed once: lanelets split to ~lane_split_length pieces, resampled to
// lane_points points, with relations and raster cell geometry in the world frame.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gohome/config.hpp"
#include "gohome/scene.hpp"

namespace gohome {

// A lanelet longer than this (m) is skipped by LaneGraph::build: resampling follows the length,
// and real lanelets are metres to kilometres long; this is a corrupt map, not a road.
inline constexpr double kMaxLaneletLength = 20000.0;
// A width attribute above this (m) is not a lane either (roads are a few lanes of 3-4 m).
inline constexpr double kMaxLaneWidth = 100.0;

enum Relation : int { kPred = 0, kSucc = 1, kLeft = 2, kRight = 3 };

// The centerline of a lanelet given by its bounds: the mean of both, each resampled to the same
// number of points evenly in arc length (the larger of their point counts and one point every
// 0.5 m of the longer bound), and the mean distance between the paired points as its width.
// LaneGraph::build uses it for a lanelet without a centerline, and the dataset readers through
// the bindings, so that a map read for training and one received by the nodelet agree.
// A bound with fewer than 2 distinct points, a non-finite coordinate or a length that overflows
// gives an empty centerline (LaneGraph::build then names the bound's fault); one longer than
// kMaxLaneletLength is not resampled by its length (LaneGraph::build skips that lanelet).
struct BoundsCenterline {
  Polyline centerline;
  double width = 0.0;
};
BoundsCenterline centerline_from_bounds(const Polyline& left, const Polyline& right);

struct LanePiece {
  int64_t lanelet_id = 0;      // source lanelet
  int piece_index = 0;         // 0..num_pieces-1 along the source lanelet
  int num_pieces = 1;
  // Across a lanelet wider than ModelConfig::lane_max_width, split into parallel sub-lanelets:
  // 0 (at the left bound) .. num_sub_lanes-1; 0 of 1 for a lanelet kept whole.
  int sub_lane = 0;
  int num_sub_lanes = 1;
  double length = 0;           // arc length of this piece (m)
  Eigen::MatrixX2d points;     // (lane_points, 2), world frame
  Eigen::MatrixX2d tangents;   // (lane_points, 2), unit
  Eigen::VectorXd widths;      // (lane_points)
  Polyline polygon;            // closed outline (left bound forward, right bound backward);
                               // the last vertex joins the first, which is not repeated
  std::array<std::vector<int>, kNumRelations> relations;  // neighbour piece indices per relation
  // Raster cells, world frame, flat index i*raster_cols + j.
  Eigen::MatrixX2d cell_xy;        // (raster_cells, 2)
  Eigen::VectorXd cell_heading;    // (raster_cells)
  Eigen::VectorXd cell_curvature;  // (raster_cells)
  Eigen::VectorXf cell_occupancy;  // (raster_cells), 0 or 1
};

class LaneGraph {
 public:
  LaneGraph() = default;
  // Lanelets that cannot be used (fewer than 2 points, NaN, no width) are skipped and listed
  // in warnings(); links to unknown ids are dropped and listed too. Never throws on bad lanelets.
  static LaneGraph build(const std::vector<Lanelet>& lanelets, const ModelConfig& cfg);

  const std::vector<LanePiece>& pieces() const { return pieces_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  bool empty() const { return pieces_.empty(); }
  // Indices of the pieces whose polygon contains the world point, ascending.
  std::vector<int> pieces_containing(const Vec2& world) const;
  // Distance from a world point to the nearest resampled centerline point of any piece (inf if empty).
  double distance_to_nearest_lane(const Vec2& world) const;
  // Candidate pieces for a query: every piece with a resampled point inside the axis-aligned box
  // |x - cx|, |y - cy| <= half_extent is listed (others may be too), each once, in no set order.
  // `out` is cleared and reused (allocation-free once its capacity reaches pieces().size()).
  void pieces_near(const Vec2& world, double half_extent, std::vector<int>& out) const;

  // Choices where the spec leaves room (docs/architecture.md, "Lane graph"):
  //  - n = max(1, std::lround(length / lane_split_length)): halves round away from zero (3.5 -> 4).
  //  - A lanelet with fewer than 2 centerline points uses the mean of its bounds when both have
  //    2 or more points; with both bounds, widths come from them (distance from the centerline
  //    point to each bound, summed), else from the width attribute.
  //  - Headings (tangents) are interpolated in angle between the headings of consecutive polyline
  //    segments, each taken at its midpoint (exact on a regularly sampled circle); constant
  //    before the first and after the last midpoint.
  //  - Cell curvature is the heading change over [s-1 m, s+1 m] divided by its length (the window
  //    starts no earlier than the first segment midpoint), stable on coarsely sampled curves.
  //  - The first occurrence of a duplicate id is kept; every skipped lanelet, duplicate and
  //    dropped link gives one warning naming the lanelet.

 private:
  // Uniform grid over the map: for each cell, the items (piece indices, or flat point indices
  // piece*lane_points + k) whose bounding box touches it; compressed row storage.
  struct Grid {
    double origin_x = 0, origin_y = 0, cell = 1;
    int nx = 0, ny = 0;
    std::vector<int> start;  // (nx*ny + 1)
    std::vector<int> items;
    int cx(double x) const;  // cell column, clamped to [0, nx)
    int cy(double y) const;
  };
  struct Box {
    double x0, y0, x1, y1;
  };
  std::vector<LanePiece> pieces_;
  std::vector<std::string> warnings_;
  std::vector<Box> polygon_box_;  // per piece: bounds of polygon and points
  std::vector<Box> points_box_;   // per piece: bounds of the resampled points
  Grid piece_grid_;               // items: pieces, by polygon_box_
  Grid point_grid_;               // items: flat point indices
  int lane_points_ = 0;
  void build_index();
};

}  // namespace gohome
