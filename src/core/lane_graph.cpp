// Map pre-processing (docs/architecture.md, "Lane graph").
#include "gohome/lane_graph.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "gohome/input_check.hpp"

namespace gohome {
namespace {

constexpr double kMinSegment = 1e-9;    // consecutive points closer than this are merged (m)
constexpr double kMinLength = 1e-3;     // shorter lanelets (or narrower widths) count as zero (m)
constexpr double kBoundSpacing = 0.5;   // resampling step of bounds when averaging them (m)
// Curvature is the heading change over [s-h, s+h] divided by its length; a window of a few
// polyline segments keeps it stable on coarsely sampled or kinked curves.
constexpr double kCurvatureHalfWindow = 1.0;  // m
constexpr double kMinGridCell = 10.0;         // m
constexpr int kMaxChainLanelets = 10000;      // guards raster paths against degenerate cycles

// Empty when every point is finite and within InputLimits, else what is wrong with `name`.
std::string coordinates_fault(const Polyline& line, const char* name) {
  for (const auto& p : line) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return std::string("non-finite coordinate in ") + name;
    if (std::abs(p.x()) > InputLimits::max_abs_coordinate || std::abs(p.y()) > InputLimits::max_abs_coordinate)
    {
      char buf[96];
      std::snprintf(buf, sizeof buf, "coordinate beyond %g m in %s", InputLimits::max_abs_coordinate, name);
      return buf;
    }
  }
  return {};
}

// A polyline with cumulative arc length. Evaluation before its start or past its end
// extrapolates along the first or last segment. Its heading is interpolated linearly (unwrapped)
// between the headings of consecutive segments, each taken at the segment's midpoint; it is
// constant before the first and after the last midpoint. On a regularly sampled circle this is
// the exact tangent, and its slope the exact curvature.
struct ArcLengthPath {
  Polyline pts;
  std::vector<double> cum;
  std::vector<double> mid, theta;  // per segment: midpoint arc length, unwrapped heading

  void clear() {
    pts.clear();
    cum.clear();
    mid.clear();
    theta.clear();
  }
  void push(const Vec2& p) {
    if (pts.empty()) {
      cum.push_back(0.0);
      pts.push_back(p);
      return;
    }
    const Vec2 d = p - pts.back();
    const double len = d.norm();
    if (len < kMinSegment) return;
    mid.push_back(cum.back() + 0.5 * len);
    const double a = std::atan2(d.y(), d.x());
    theta.push_back(theta.empty() ? a : theta.back() + std::remainder(a - theta.back(), 2.0 * kPi));
    cum.push_back(cum.back() + len);
    pts.push_back(p);
  }
  void assign(const Polyline& line) {
    clear();
    for (const auto& p : line) push(p);
  }
  size_t size() const { return pts.size(); }
  double length() const { return cum.empty() ? 0.0 : cum.back(); }
  // Segment [k, k+1] that holds arc length s, clamped to the first and last segments.
  size_t segment(double s) const {
    const auto it = std::upper_bound(cum.begin(), cum.end(), s);
    const long k = static_cast<long>(it - cum.begin()) - 1;
    return static_cast<size_t>(std::clamp<long>(k, 0, static_cast<long>(pts.size()) - 2));
  }
  Vec2 point(double s) const {
    const size_t k = segment(s);
    const double u = (s - cum[k]) / (cum[k + 1] - cum[k]);
    return pts[k] + u * (pts[k + 1] - pts[k]);
  }
  double heading(double s) const {
    const size_t m = mid.size();
    if (m == 1 || s <= mid.front()) return theta.front();
    if (s >= mid.back()) return theta.back();
    const size_t k = static_cast<size_t>(std::upper_bound(mid.begin(), mid.end(), s) - mid.begin()) - 1;
    const double u = (s - mid[k]) / (mid[k + 1] - mid[k]);
    return theta[k] + u * (theta[k + 1] - theta[k]);
  }
  Vec2 tangent(double s) const {
    const double a = heading(s);
    return Vec2(std::cos(a), std::sin(a));
  }
  // Signed curvature over [s-h, s+h], the start clamped to the first midpoint (where the
  // heading starts to be known); 0 where the window is empty.
  double curvature(double s, double h) const {
    const double a = std::max(s - h, mid.front()), b = s + h;
    if (b - a < 1e-9) return 0.0;
    return (heading(b) - heading(a)) / (b - a);
  }
  double distance_to(const Vec2& q) const {
    double best = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k + 1 < pts.size(); ++k) {
      const Vec2 ab = pts[k + 1] - pts[k];
      const double u = std::clamp((q - pts[k]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (pts[k] + u * ab - q).norm());
    }
    return best;
  }
};

bool point_in_polygon(const Polyline& poly, const Vec2& p) {
  bool inside = false;
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

// Two bounds resampled to the same number of points evenly in arc length, paired point by point:
// the larger of their point counts, and one point every kBoundSpacing of the longer bound when it
// is not longer than kMaxLaneletLength. Both paths have 2 or more points and finite lengths.
void pair_bounds(const ArcLengthPath& left, size_t left_points, const ArcLengthPath& right,
                 size_t right_points, Polyline& a, Polyline& b) {
  const double ll = left.length(), lr = right.length();
  size_t n = std::max(left_points, right_points);
  if (std::max(ll, lr) <= kMaxLaneletLength)
    n = std::max(n, static_cast<size_t>(std::ceil(std::max(ll, lr) / kBoundSpacing)) + 1);
  a.resize(n);
  b.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const double u = static_cast<double>(k) / static_cast<double>(n - 1);
    a[k] = left.point(u * ll);
    b[k] = right.point(u * lr);
  }
}

bool all_finite(const Polyline& line) {
  return std::all_of(line.begin(), line.end(), [](const Vec2& p) { return p.allFinite(); });
}

}  // namespace

BoundsCenterline centerline_from_bounds(const Polyline& left_bound, const Polyline& right_bound) {
  BoundsCenterline out;
  if (!all_finite(left_bound) || !all_finite(right_bound)) return out;
  ArcLengthPath left, right;
  left.assign(left_bound);
  right.assign(right_bound);
  if (left.size() < 2 || right.size() < 2) return out;
  const double ll = left.length(), lr = right.length();
  // Finite points near 1e308 can still give an infinite length, and then NaN points.
  if (!std::isfinite(ll) || !std::isfinite(lr)) return out;
  Polyline a, b;
  pair_bounds(left, left_bound.size(), right, right_bound.size(), a, b);
  const size_t n = a.size();
  out.centerline.reserve(n);
  double width_sum = 0.0;
  for (size_t k = 0; k < n; ++k) {
    out.centerline.push_back(0.5 * (a[k] + b[k]));
    width_sum += (a[k] - b[k]).norm();
  }
  out.width = width_sum / static_cast<double>(n);
  if (!std::isfinite(out.width) || !all_finite(out.centerline)) return {};
  return out;
}

namespace {

// One usable lanelet.
struct LaneletGeom {
  const Lanelet* src = nullptr;
  ArcLengthPath center;
  bool has_bounds = false;
  ArcLengthPath left, right;
  int num_pieces = 1;
  int first_piece = 0;
  std::array<std::vector<int>, kNumRelations> links;  // indices into the geometry list
};

std::string lanelet_name(int64_t id) { return "lanelet " + std::to_string(id); }

// Returns an empty string when the lanelet is usable (filling g), else the reason it is not.
std::string prepare(const Lanelet& l, LaneletGeom& g) {
  g.src = &l;
  for (auto [line, name] : {std::make_pair(&l.centerline, "centerline"), std::make_pair(&l.left_bound, "left_bound"),
                            std::make_pair(&l.right_bound, "right_bound")}) {
    std::string fault = coordinates_fault(*line, name);
    if (!fault.empty()) return fault;
  }
  g.left.assign(l.left_bound);
  g.right.assign(l.right_bound);
  g.has_bounds = g.left.size() >= 2 && g.right.size() >= 2;
  // Resampling follows the length (points every kBoundSpacing, pieces every lane_split_length):
  // a lanelet thousands of km long would take gigabytes. Real lanelets are metres to km.
  for (auto [line, name] : {std::make_pair(&g.left, "left_bound"), std::make_pair(&g.right, "right_bound")})
    if (line->size() >= 2 && line->length() > kMaxLaneletLength)
      return std::string(name) + " longer than " + std::to_string(static_cast<int>(kMaxLaneletLength)) + " m";

  if (l.centerline.size() >= 2) {
    g.center.assign(l.centerline);
  } else if (g.has_bounds) {
    g.center.assign(centerline_from_bounds(l.left_bound, l.right_bound).centerline);
  } else {
    return "fewer than 2 centerline points and no usable left/right bounds";
  }
  if (g.center.size() < 2 || g.center.length() < kMinLength) return "zero length";
  if (g.center.length() > kMaxLaneletLength)
    return "centerline longer than " + std::to_string(static_cast<int>(kMaxLaneletLength)) + " m";
  if (!g.has_bounds && !(std::isfinite(l.width) && l.width >= kMinLength))
    return "no width (no left/right bounds and no positive width attribute)";
  if (!g.has_bounds && l.width > kMaxLaneWidth)  // 4e217 m (fuzz_lane_graph) became inf in the features
    return "width attribute " + std::to_string(l.width) + " m above " + std::to_string(static_cast<int>(kMaxLaneWidth)) + " m";
  return {};
}

// Piece j of g: resampled points, tangents, widths and the polygon.
LanePiece make_piece(const LaneletGeom& g, int j, int num_points) {
  const double len = g.center.length();
  const double s0 = len * j / g.num_pieces, s1 = len * (j + 1) / g.num_pieces;
  LanePiece p;
  p.lanelet_id = g.src->id;
  p.piece_index = j;
  p.num_pieces = g.num_pieces;
  p.length = s1 - s0;
  p.points.resize(num_points, 2);
  p.tangents.resize(num_points, 2);
  p.widths.resize(num_points);
  Polyline left(num_points), right(num_points);
  for (int k = 0; k < num_points; ++k) {
    const double s = s0 + (s1 - s0) * k / (num_points - 1);
    const Vec2 c = g.center.point(s);
    const Vec2 t = g.center.tangent(s);
    const Vec2 n(-t.y(), t.x());
    double dl, dr;
    if (g.has_bounds) {
      dl = g.left.distance_to(c);
      dr = g.right.distance_to(c);
    } else {
      dl = dr = 0.5 * g.src->width;
    }
    p.points.row(k) = c.transpose();
    p.tangents.row(k) = t.transpose();
    p.widths[k] = dl + dr;
    left[k] = c + dl * n;
    right[k] = c - dr * n;
  }
  p.polygon = left;
  p.polygon.insert(p.polygon.end(), right.rbegin(), right.rend());
  return p;
}

}  // namespace

int LaneGraph::Grid::cx(double x) const {
  const double f = std::floor((x - origin_x) / cell);
  return static_cast<int>(std::clamp(f, 0.0, static_cast<double>(nx - 1)));
}
int LaneGraph::Grid::cy(double y) const {
  const double f = std::floor((y - origin_y) / cell);
  return static_cast<int>(std::clamp(f, 0.0, static_cast<double>(ny - 1)));
}

namespace {

// The steps of LaneGraph::build. Skipped lanelets are named in warnings and their ids kept in
// skipped, so that links to them can say why they are dropped.
struct BuildState {
  std::vector<LaneletGeom> geoms;
  std::unordered_map<int64_t, int> index_of;  // lanelet id -> geoms index
  std::unordered_set<int64_t> skipped;
  std::vector<std::string>* warnings;
  void warn(const std::string& w) const { warnings->push_back(w); }
};

// 0. Wide lanelets become parallel sub-lanelets (ModelConfig::lane_max_width > 0): a lane raster
// reaches raster_width / 2 to each side of its centerline (the paper's 4 m across), and some
// INTERACTION maps draw a roundabout's lanes or a flared entry as one lanelet up to 18 m wide, where
// a quarter of the moving vehicles are farther than that from the centerline (docs/architecture.md,
// "Lane graph"). Sub-lanelet k of n lies between the fractions k/n and (k+1)/n of the way from the
// left bound to the right one, each bound resampled evenly in arc length; n = ceil(median width
// / lane_max_width), at most kMaxSubLanes. The first keeps the lanelet's id, the others get ids
// unused in the map. Links into a split lanelet go to the sub-lanelets whose fraction range
// overlaps the linking one's (predecessors, successors), to its rightmost (as a left neighbour)
// or its leftmost (as a right neighbour); sub-lanelets are each other's neighbours.
constexpr int kMaxSubLanes = 8;

struct SplitMap {
  std::vector<Lanelet> lanelets;
  struct Sub {
    int64_t source = 0;
    int k = 0, n = 1;
  };
  std::unordered_map<int64_t, Sub> sub_of;  // ids of the sub-lanelets of split lanelets
};

// The bounds of a lanelet paired point by point (pair_bounds), or false when the
// lanelet cannot be split (no two usable bounds: LaneGraph::build then judges it as it is).
bool paired_bounds(const Lanelet& l, Polyline& left, Polyline& right) {
  if (l.left_bound.size() < 2 || l.right_bound.size() < 2) return false;
  if (!coordinates_fault(l.left_bound, "left_bound").empty() || !coordinates_fault(l.right_bound, "right_bound").empty())
    return false;
  ArcLengthPath a, b;
  a.assign(l.left_bound);
  b.assign(l.right_bound);
  if (a.size() < 2 || b.size() < 2 || a.length() > kMaxLaneletLength || b.length() > kMaxLaneletLength) return false;
  pair_bounds(a, l.left_bound.size(), b, l.right_bound.size(), left, right);  // as centerline_from_bounds pairs them
  return true;
}

SplitMap split_wide_lanelets(const std::vector<Lanelet>& lanelets, double max_width, std::vector<std::string>& warnings) {
  SplitMap out;
  // Pass 1: how many sub-lanelets each (first occurrence of an) id becomes, and their ids.
  std::unordered_set<int64_t> used;
  int64_t top = std::numeric_limits<int64_t>::min();
  for (const auto& l : lanelets) {
    for (const auto* list : {&l.predecessors, &l.successors, &l.left_neighbors, &l.right_neighbors})
      for (int64_t id : *list) top = std::max(top, id);
    used.insert(l.id);
    top = std::max(top, l.id);
  }
  std::unordered_map<int64_t, std::vector<int64_t>> subs;  // split lanelets only
  std::unordered_map<int64_t, std::pair<Polyline, Polyline>> bounds;
  std::unordered_set<int64_t> considered;
  for (const auto& l : lanelets) {
    if (!considered.insert(l.id).second) continue;  // a duplicate id: collect_usable keeps the first
    Polyline left, right;
    if (!paired_bounds(l, left, right)) continue;
    // The median width, not the largest: a lane that only flares where it meets a junction
    // stays whole (at the INTERACTION intersections many do).
    std::vector<double> widths(left.size());
    for (size_t i = 0; i < left.size(); ++i) widths[i] = (left[i] - right[i]).norm();
    std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
    const double median = widths[widths.size() / 2];
    int n = static_cast<int>(std::ceil(median / max_width - 1e-9));
    if (n <= 1) continue;
    if (n > kMaxSubLanes) {
      warnings.push_back("lanelet " + std::to_string(l.id) + ": " + std::to_string(median) + " m wide, split into " +
                         std::to_string(kMaxSubLanes) + " sub-lanelets only (lane_max_width " +
                         std::to_string(max_width) + " m)");
      n = kMaxSubLanes;
    }
    if (top > std::numeric_limits<int64_t>::max() - n) continue;  // no fresh ids: left whole
    std::vector<int64_t> ids{l.id};
    while (static_cast<int>(ids.size()) < n) {
      ++top;
      if (used.insert(top).second) ids.push_back(top);
    }
    subs[l.id] = std::move(ids);
    bounds[l.id] = {std::move(left), std::move(right)};
  }
  // Pass 2: the map with the links re-aimed; `k of n` is the linking lanelet's own fraction.
  const auto remap = [&](const std::vector<int64_t>& list, int relation, int k, int n) {
    std::vector<int64_t> ids;
    for (int64_t id : list) {
      const auto it = subs.find(id);
      if (it == subs.end()) {
        ids.push_back(id);
        continue;
      }
      const std::vector<int64_t>& to = it->second;
      const int m = static_cast<int>(to.size());
      if (relation == kLeft) {
        ids.push_back(to.back());
      } else if (relation == kRight) {
        ids.push_back(to.front());
      } else {
        for (int j = 0; j < m; ++j)  // [j/m, (j+1)/m) overlaps [k/n, (k+1)/n)
          if (static_cast<long long>(j) * n < static_cast<long long>(k + 1) * m &&
              static_cast<long long>(j + 1) * n > static_cast<long long>(k) * m)
            ids.push_back(to[j]);
      }
    }
    return ids;
  };
  std::unordered_set<int64_t> emitted;
  for (const auto& l : lanelets) {
    const auto it = subs.find(l.id);
    if (it == subs.end() || !emitted.insert(l.id).second) {  // whole, or a duplicate id
      Lanelet c = l;
      c.predecessors = remap(l.predecessors, kPred, 0, 1);
      c.successors = remap(l.successors, kSucc, 0, 1);
      c.left_neighbors = remap(l.left_neighbors, kLeft, 0, 1);
      c.right_neighbors = remap(l.right_neighbors, kRight, 0, 1);
      out.lanelets.push_back(std::move(c));
      continue;
    }
    const std::vector<int64_t>& ids = it->second;
    const auto& [left, right] = bounds.at(l.id);
    const int n = static_cast<int>(ids.size());
    for (int k = 0; k < n; ++k) {
      Lanelet c;
      c.id = ids[k];
      c.width = l.width / n;
      c.left_bound.resize(left.size());
      c.right_bound.resize(left.size());
      for (size_t i = 0; i < left.size(); ++i) {
        const Vec2 across = right[i] - left[i];
        c.left_bound[i] = left[i] + across * (static_cast<double>(k) / n);
        c.right_bound[i] = left[i] + across * (static_cast<double>(k + 1) / n);
      }
      c.predecessors = remap(l.predecessors, kPred, k, n);
      c.successors = remap(l.successors, kSucc, k, n);
      c.left_neighbors = k > 0 ? std::vector<int64_t>{ids[k - 1]} : remap(l.left_neighbors, kLeft, k, n);
      c.right_neighbors = k < n - 1 ? std::vector<int64_t>{ids[k + 1]} : remap(l.right_neighbors, kRight, k, n);
      out.sub_of[c.id] = {l.id, k, n};
      out.lanelets.push_back(std::move(c));
    }
  }
  return out;
}

// 1. Usable lanelets; the first occurrence of an id decides.
void collect_usable(const std::vector<Lanelet>& lanelets, BuildState& b) {
  std::unordered_set<int64_t> seen;
  for (const auto& l : lanelets) {
    if (!seen.insert(l.id).second) {
      b.warn(lanelet_name(l.id) + ": duplicate id, keeping the first occurrence");
      continue;
    }
    LaneletGeom g;
    const std::string why = prepare(l, g);
    if (!why.empty()) {
      b.warn(lanelet_name(l.id) + " skipped: " + why);
      b.skipped.insert(l.id);
      continue;
    }
    b.index_of[l.id] = static_cast<int>(b.geoms.size());
    b.geoms.push_back(std::move(g));
  }
}

// 2. Pieces; a lanelet whose bounds give no width anywhere is dropped here.
void split_into_pieces(const ModelConfig& cfg, BuildState& b, std::vector<LanePiece>& out) {
  std::vector<LaneletGeom> kept;
  std::unordered_map<int64_t, int> kept_index;
  for (auto& g : b.geoms) {
    g.num_pieces = std::max(1, static_cast<int>(std::lround(g.center.length() / cfg.lane_split_length)));
    std::vector<LanePiece> pieces;
    double max_width = 0;
    for (int j = 0; j < g.num_pieces; ++j) {
      pieces.push_back(make_piece(g, j, cfg.lane_points));
      max_width = std::max(max_width, pieces.back().widths.maxCoeff());
    }
    if (!(max_width >= kMinLength)) {
      b.warn(lanelet_name(g.src->id) + " skipped: no width (left and right bounds coincide)");
      b.skipped.insert(g.src->id);
      continue;
    }
    g.first_piece = static_cast<int>(out.size());
    for (auto& p : pieces) out.push_back(std::move(p));
    kept_index[g.src->id] = static_cast<int>(kept.size());
    kept.push_back(std::move(g));
  }
  b.geoms = std::move(kept);
  b.index_of = std::move(kept_index);
}

// 3. Lanelet links, unknown or skipped targets dropped.
void link_lanelets(BuildState& b) {
  static const char* kRelationName[kNumRelations] = {"predecessor", "successor", "left neighbour",
                                                     "right neighbour"};
  for (auto& g : b.geoms) {
    const std::vector<int64_t>* lists[kNumRelations] = {&g.src->predecessors, &g.src->successors,
                                                        &g.src->left_neighbors, &g.src->right_neighbors};
    for (int r = 0; r < kNumRelations; ++r) {
      for (int64_t id : *lists[r]) {
        const auto it = b.index_of.find(id);
        if (it == b.index_of.end()) {
          b.warn(lanelet_name(g.src->id) + ": " + kRelationName[r] + " " + std::to_string(id) +
                 (b.skipped.count(id) ? " was skipped" : " is unknown") + ", link dropped");
          continue;
        }
        auto& links = g.links[r];
        if (std::find(links.begin(), links.end(), it->second) == links.end()) links.push_back(it->second);
      }
    }
  }
}

// 4. Piece relations: along the lanelet, across its links, and neighbours by overlapping
// normalised arc-length intervals.
void relate_pieces(const std::vector<LaneletGeom>& geoms, std::vector<LanePiece>& pieces) {
  for (const auto& g : geoms) {
    const int n = g.num_pieces;
    for (int j = 0; j < n; ++j) {
      auto& rel = pieces[g.first_piece + j].relations;
      if (j > 0) {
        rel[kPred].push_back(g.first_piece + j - 1);
      } else {
        for (int b : g.links[kPred]) rel[kPred].push_back(geoms[b].first_piece + geoms[b].num_pieces - 1);
      }
      if (j + 1 < n) {
        rel[kSucc].push_back(g.first_piece + j + 1);
      } else {
        for (int b : g.links[kSucc]) rel[kSucc].push_back(geoms[b].first_piece);
      }
      const double lo = static_cast<double>(j) / n, hi = static_cast<double>(j + 1) / n;
      for (int r : {kLeft, kRight}) {
        for (int b : g.links[r]) {
          const int nb = geoms[b].num_pieces;
          for (int k = 0; k < nb; ++k) {
            const double blo = static_cast<double>(k) / nb, bhi = static_cast<double>(k + 1) / nb;
            if (std::min(hi, bhi) - std::max(lo, blo) > 1e-12) rel[r].push_back(geoms[b].first_piece + k);
          }
        }
      }
    }
  }
}

// The path a piece's raster follows: the piece's centerline from its start, continued on the
// first successor chain (lowest piece index) until it is `needed` long or the chain ends.
void raster_path(const std::vector<LaneletGeom>& geoms, const std::vector<int>& geom_of_piece,
                 const std::vector<LanePiece>& pieces, size_t q, double needed, ArcLengthPath& path) {
  const LanePiece& piece = pieces[q];
  const LaneletGeom& g = geoms[geom_of_piece[q]];
  const double s0 = g.center.length() * piece.piece_index / piece.num_pieces;
  path.clear();
  path.push(g.center.point(s0));
  for (size_t k = 0; k < g.center.size(); ++k)
    if (g.center.cum[k] > s0) path.push(g.center.pts[k]);
  int last = g.first_piece + g.num_pieces - 1;
  for (int hops = 0; path.length() < needed && hops < kMaxChainLanelets; ++hops) {
    const auto& succ = pieces[last].relations[kSucc];
    if (succ.empty()) break;
    const int next = *std::min_element(succ.begin(), succ.end());
    const LaneletGeom& h = geoms[geom_of_piece[next]];
    for (const auto& p : h.center.pts) path.push(p);
    last = h.first_piece + h.num_pieces - 1;
  }
}

// Cell (i, j) of a piece's raster: position, heading and curvature of the path at arc length
// (i + 0.5) res, lateral offset (j + 0.5) res - width/2; occupied inside the piece's width.
void fill_raster_cells(const ArcLengthPath& path, const ModelConfig& cfg, LanePiece& piece) {
  const int rows = cfg.raster_rows(), cols = cfg.raster_cols(), num_points = cfg.lane_points;
  const double res = cfg.raster_resolution;
  const int cells = rows * cols;
  piece.cell_xy.resize(cells, 2);
  piece.cell_heading.resize(cells);
  piece.cell_curvature.resize(cells);
  piece.cell_occupancy.resize(cells);
  for (int i = 0; i < rows; ++i) {
    const double s = (i + 0.5) * res;
    const Vec2 c = path.point(s);
    const double heading = path.heading(s);
    const Vec2 n(-std::sin(heading), std::cos(heading));
    const double kappa = std::clamp(path.curvature(s, kCurvatureHalfWindow), -1.0, 1.0);
    double width = 0;  // only needed inside the piece
    const bool along = s <= piece.length;
    if (along) {
      const double u = s / piece.length * (num_points - 1);
      const int k = std::min(static_cast<int>(u), num_points - 2);
      width = piece.widths[k] + (u - k) * (piece.widths[k + 1] - piece.widths[k]);
    }
    for (int j = 0; j < cols; ++j) {
      const double d = -0.5 * cfg.raster_width + (j + 0.5) * res;
      const int idx = i * cols + j;
      piece.cell_xy.row(idx) = (c + d * n).transpose();
      piece.cell_heading[idx] = heading;
      piece.cell_curvature[idx] = kappa;
      piece.cell_occupancy[idx] = (along && std::abs(d) <= 0.5 * width) ? 1.0f : 0.0f;
    }
  }
}

// 5. Raster cells along each piece, continued on the first successor chain, then straight.
void rasterize_pieces(const std::vector<LaneletGeom>& geoms, const ModelConfig& cfg,
                      std::vector<LanePiece>& pieces) {
  std::vector<int> geom_of_piece(pieces.size());
  for (size_t gi = 0; gi < geoms.size(); ++gi)
    for (int j = 0; j < geoms[gi].num_pieces; ++j) geom_of_piece[geoms[gi].first_piece + j] = static_cast<int>(gi);
  const double needed = cfg.raster_rows() * cfg.raster_resolution + kCurvatureHalfWindow;
  ArcLengthPath path;
  for (size_t q = 0; q < pieces.size(); ++q) {
    raster_path(geoms, geom_of_piece, pieces, q, needed, path);
    fill_raster_cells(path, cfg, pieces[q]);
  }
}

}  // namespace

LaneGraph LaneGraph::build(const std::vector<Lanelet>& lanelets, const ModelConfig& cfg) {
  cfg.validate();
  LaneGraph graph;
  BuildState b;
  b.warnings = &graph.warnings_;
  SplitMap split;
  if (cfg.lane_max_width > 0) split = split_wide_lanelets(lanelets, cfg.lane_max_width, graph.warnings_);
  collect_usable(cfg.lane_max_width > 0 ? split.lanelets : lanelets, b);
  split_into_pieces(cfg, b, graph.pieces_);
  link_lanelets(b);
  relate_pieces(b.geoms, graph.pieces_);
  rasterize_pieces(b.geoms, cfg, graph.pieces_);
  for (auto& p : graph.pieces_) {  // pieces name the map's lanelet, and which sub-lanelet of it
    const auto it = split.sub_of.find(p.lanelet_id);
    if (it == split.sub_of.end()) continue;
    p.lanelet_id = it->second.source;
    p.sub_lane = it->second.k;
    p.num_sub_lanes = it->second.n;
  }
  graph.lane_points_ = cfg.lane_points;
  graph.build_index();
  return graph;
}

void LaneGraph::build_index() {
  const size_t np = pieces_.size();
  polygon_box_.resize(np);
  points_box_.resize(np);
  piece_grid_ = Grid{};
  point_grid_ = Grid{};
  if (np == 0) return;
  const double inf = std::numeric_limits<double>::infinity();
  Box all{inf, inf, -inf, -inf};
  auto extend = [](Box& b, const Vec2& p) {
    b.x0 = std::min(b.x0, p.x());
    b.y0 = std::min(b.y0, p.y());
    b.x1 = std::max(b.x1, p.x());
    b.y1 = std::max(b.y1, p.y());
  };
  for (size_t q = 0; q < np; ++q) {
    Box pts{inf, inf, -inf, -inf};
    for (Eigen::Index k = 0; k < pieces_[q].points.rows(); ++k) extend(pts, pieces_[q].points.row(k).transpose());
    Box poly = pts;
    for (const auto& v : pieces_[q].polygon) extend(poly, v);
    points_box_[q] = pts;
    polygon_box_[q] = poly;
    extend(all, Vec2(poly.x0, poly.y0));
    extend(all, Vec2(poly.x1, poly.y1));
  }
  // Cell size: at least kMinGridCell, coarser when the map is large and sparse.
  const double max_cells = std::max(4096.0, 8.0 * static_cast<double>(np));
  double cell = kMinGridCell;
  auto count = [&](double c) {
    return (std::floor((all.x1 - all.x0) / c) + 1) * (std::floor((all.y1 - all.y0) / c) + 1);
  };
  while (count(cell) > max_cells) cell *= 2;
  for (Grid* g : {&piece_grid_, &point_grid_}) {
    g->origin_x = all.x0;
    g->origin_y = all.y0;
    g->cell = cell;
    g->nx = static_cast<int>(std::floor((all.x1 - all.x0) / cell)) + 1;
    g->ny = static_cast<int>(std::floor((all.y1 - all.y0) / cell)) + 1;
    g->start.assign(static_cast<size_t>(g->nx) * g->ny + 1, 0);
  }

  // Two passes each (count, then fill) give compressed rows without per-cell vectors.
  auto fill = [](Grid& g, auto&& for_each_item_cell) {
    for_each_item_cell([&g](int, int c) { ++g.start[c + 1]; });
    for (size_t c = 1; c < g.start.size(); ++c) g.start[c] += g.start[c - 1];
    g.items.assign(g.start.back(), 0);
    std::vector<int> next(g.start.begin(), g.start.end() - 1);
    for_each_item_cell([&g, &next](int item, int c) { g.items[next[c]++] = item; });
  };
  fill(piece_grid_, [this](auto&& emit) {
    for (size_t q = 0; q < polygon_box_.size(); ++q) {
      const Box& b = polygon_box_[q];
      for (int y = piece_grid_.cy(b.y0); y <= piece_grid_.cy(b.y1); ++y)
        for (int x = piece_grid_.cx(b.x0); x <= piece_grid_.cx(b.x1); ++x)
          emit(static_cast<int>(q), y * piece_grid_.nx + x);
    }
  });
  fill(point_grid_, [this](auto&& emit) {
    for (size_t q = 0; q < pieces_.size(); ++q)
      for (Eigen::Index k = 0; k < pieces_[q].points.rows(); ++k) {
        const double x = pieces_[q].points(k, 0), y = pieces_[q].points(k, 1);
        emit(static_cast<int>(q) * lane_points_ + static_cast<int>(k),
             point_grid_.cy(y) * point_grid_.nx + point_grid_.cx(x));
      }
  });
}

std::vector<int> LaneGraph::pieces_containing(const Vec2& world) const {
  std::vector<int> out;
  if (pieces_.empty() || !std::isfinite(world.x()) || !std::isfinite(world.y())) return out;
  const Grid& g = piece_grid_;
  const int c = g.cy(world.y()) * g.nx + g.cx(world.x());
  for (int k = g.start[c]; k < g.start[c + 1]; ++k) {
    const int q = g.items[k];
    const Box& b = polygon_box_[q];
    if (world.x() < b.x0 || world.x() > b.x1 || world.y() < b.y0 || world.y() > b.y1) continue;
    if (point_in_polygon(pieces_[q].polygon, world)) out.push_back(q);
  }
  std::sort(out.begin(), out.end());
  return out;
}

double LaneGraph::distance_to_nearest_lane(const Vec2& world) const {
  const double inf = std::numeric_limits<double>::infinity();
  if (pieces_.empty() || !std::isfinite(world.x()) || !std::isfinite(world.y())) return inf;
  const Grid& g = point_grid_;
  // Query cell, unclamped; rings of cells around it are searched outwards. Points in ring r+1
  // and beyond are at least r*cell away, which bounds the search.
  const double lim = 1e9;
  const long long qx = static_cast<long long>(std::clamp(std::floor((world.x() - g.origin_x) / g.cell), -lim, lim));
  const long long qy = static_cast<long long>(std::clamp(std::floor((world.y() - g.origin_y) / g.cell), -lim, lim));
  const long long nx = g.nx, ny = g.ny;
  const long long r0 = std::max({0LL, -qx, qx - (nx - 1), -qy, qy - (ny - 1)});
  const long long rmax = std::max({std::llabs(qx), std::llabs(qx - (nx - 1)), std::llabs(qy), std::llabs(qy - (ny - 1))});
  double best2 = inf;
  auto visit = [&](long long x, long long y) {
    if (x < 0 || x >= nx || y < 0 || y >= ny) return;
    const int c = static_cast<int>(y * nx + x);
    for (int k = g.start[c]; k < g.start[c + 1]; ++k) {
      const int item = g.items[k];
      const auto& pts = pieces_[item / lane_points_].points;
      const int row = item % lane_points_;
      const double dx = pts(row, 0) - world.x(), dy = pts(row, 1) - world.y();
      best2 = std::min(best2, dx * dx + dy * dy);
    }
  };
  for (long long r = r0; r <= rmax; ++r) {
    const long long x_lo = std::max(qx - r, 0LL), x_hi = std::min(qx + r, nx - 1);
    for (long long x = x_lo; x <= x_hi; ++x) {
      visit(x, qy - r);
      if (r > 0) visit(x, qy + r);
    }
    const long long y_lo = std::max(qy - r + 1, 0LL), y_hi = std::min(qy + r - 1, ny - 1);
    for (long long y = y_lo; y <= y_hi; ++y) {
      visit(qx - r, y);
      if (r > 0) visit(qx + r, y);
    }
    const double bound = static_cast<double>(r) * g.cell;
    if (best2 <= bound * bound) break;
  }
  return std::sqrt(best2);
}

void LaneGraph::pieces_near(const Vec2& world, double half_extent, std::vector<int>& out) const {
  out.clear();
  if (pieces_.empty()) return;
  const double qx0 = world.x() - half_extent, qx1 = world.x() + half_extent;
  const double qy0 = world.y() - half_extent, qy1 = world.y() + half_extent;
  const Grid& g = piece_grid_;
  const int x0 = g.cx(qx0), x1 = g.cx(qx1), y0 = g.cy(qy0), y1 = g.cy(qy1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const int c = y * g.nx + x;
      for (int k = g.start[c]; k < g.start[c + 1]; ++k) {
        const int q = g.items[k];
        const Box& pb = polygon_box_[q];
        // Report a piece only from the first of its cells inside the query range: once each.
        if (x != std::max(g.cx(pb.x0), x0) || y != std::max(g.cy(pb.y0), y0)) continue;
        const Box& b = points_box_[q];
        if (b.x1 < qx0 || b.x0 > qx1 || b.y1 < qy0 || b.y0 > qy1) continue;
        out.push_back(q);
      }
    }
}

}  // namespace gohome
