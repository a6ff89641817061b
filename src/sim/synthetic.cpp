#include "gohome/sim/synthetic.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <unordered_map>

#include "gohome/errors.hpp"
#include "gohome/sim/geo.hpp"

namespace gohome::synthetic {
namespace {


// ---- map geometry (docs/synthetic.md) ----
constexpr double kLaneWidth = 3.5;
constexpr double kPointSpacing = 1.0;       // m between centreline/bound points (at most)
constexpr double kMaxLaneletLength = 40.0;  // longer lanes are split into equal lanelets
constexpr double kJunctionHalfSize = 12.0;  // approaches end this far from a junction's centre
constexpr double kArmLength = 60.0;         // approach roads of the single-junction layouts
constexpr double kGridRoadLength = 40.0;    // road between two grid junctions, and border stubs
constexpr double kJointTolerance = 1e-9;    // successor starts must equal predecessor ends

// ---- motion model ----
constexpr double kCruiseMin = 6.0, kCruiseMax = 15.0;  // m/s
constexpr double kLateralAccel = 2.5;                  // m/s^2, curve speed limit
constexpr double kAccelMin = 1.0, kAccelMax = 2.0;     // m/s^2, per agent
constexpr double kDecelMin = 1.5, kDecelMax = 2.5;     // m/s^2, per agent
constexpr double kSpawnGap = 8.0;        // m bumper to bumper on the same lane at spawn
constexpr double kFollowGap = 2.0;       // m bumper to bumper on the same lane later on
constexpr double kSameLaneLateral = 2.0;  // m: closer than this laterally and aligned = same lane
constexpr double kLateStartProb = 0.15, kEarlyLeaveProb = 0.1;
constexpr int kSpawnAttempts = 60;
constexpr double kPedestrianOffset = 1.5;  // m beyond the outer lane edge
constexpr double kPedSpeedMin = 1.0, kPedSpeedMax = 1.6;

Vec2 dir(double h) { return Vec2(std::cos(h), std::sin(h)); }
Vec2 left_normal(const Vec2& t) { return Vec2(-t.y(), t.x()); }
double heading(const Vec2& t) { return std::atan2(t.y(), t.x()); }
double wrap(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

// Deterministic for a seed on every platform: mt19937_64's output is standardised, the
// distributions of <random> are not, so uniform and normal are done here.
class Rng {
 public:
  explicit Rng(uint64_t seed) : gen_(seed) {}
  double uniform() { return static_cast<double>(gen_() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  size_t index(size_t n) { return std::min(n - 1, static_cast<size_t>(uniform() * n)); }
  double normal() {  // Box-Muller, one value per call
    double u1 = uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * uniform());
  }

 private:
  std::mt19937_64 gen_;
};

// ---- reference curves: line, circular arc, cubic Bezier; parametrised by arc length ----
struct CurvePoint {
  Vec2 p, t;  // position, unit tangent
};

class Curve {
 public:
  static Curve line(const Vec2& a, const Vec2& b) {
    Curve c;
    c.kind_ = Kind::Line;
    c.p0_ = a;
    c.length_ = (b - a).norm();
    c.h0_ = heading(b - a);
    return c;
  }
  // Starts at a with heading h, curvature kappa (> 0 turns left).
  static Curve arc(const Vec2& a, double h, double kappa, double length) {
    Curve c;
    c.kind_ = Kind::Arc;
    c.p0_ = a;
    c.h0_ = h;
    c.kappa_ = kappa;
    c.length_ = length;
    return c;
  }
  static Curve bezier(const Vec2& p0, const Vec2& p1, const Vec2& p2, const Vec2& p3) {
    Curve c;
    c.kind_ = Kind::Bezier;
    c.ctrl_ = {p0, p1, p2, p3};
    constexpr int kTable = 1024;
    c.table_u_.resize(kTable + 1);
    c.table_s_.resize(kTable + 1);
    Vec2 prev = p0;
    double s = 0;
    for (int i = 0; i <= kTable; ++i) {
      const double u = static_cast<double>(i) / kTable;
      const Vec2 q = c.bezier_point(u);
      s += (q - prev).norm();
      prev = q;
      c.table_u_[i] = u;
      c.table_s_[i] = s;
    }
    c.length_ = s;
    return c;
  }
  // From pose (a, ha) to pose (b, hb): a line when aligned, the circular arc when one fits
  // exactly (the junction turns), otherwise a cubic Bezier with tangent handles.
  static Curve connect(const Vec2& a, double ha, const Vec2& b, double hb) {
    const Vec2 chord = b - a;
    const double d = chord.norm();
    const double turn = wrap(hb - ha);
    if (std::abs(turn) < 1e-9 && std::abs(wrap(heading(chord) - ha)) < 1e-9) return line(a, b);
    if (std::abs(turn) > 1e-9 && std::abs(wrap(heading(chord) - (ha + turn / 2))) < 1e-9) {
      const double radius = d / (2 * std::sin(std::abs(turn) / 2));
      return arc(a, ha, (turn > 0 ? 1.0 : -1.0) / radius, radius * std::abs(turn));
    }
    const double handle = 0.4 * d;
    return bezier(a, a + handle * dir(ha), b - handle * dir(hb), b);
  }

  double length() const { return length_; }
  // Upper bound of |curvature| (for the lengths of lanes offset from this curve).
  double max_abs_curvature() const { return kind_ == Kind::Arc ? std::abs(kappa_) : 0.0; }

  CurvePoint at(double s) const {
    switch (kind_) {
      case Kind::Line: return {p0_ + s * dir(h0_), dir(h0_)};
      case Kind::Arc: {
        const double h = h0_ + kappa_ * s;
        if (std::abs(kappa_ * s) < 1e-12) return {p0_ + s * dir(h0_), dir(h0_)};
        const Vec2 p = p0_ + Vec2(std::sin(h) - std::sin(h0_), std::cos(h0_) - std::cos(h)) / kappa_;
        return {p, dir(h)};
      }
      case Kind::Bezier: {
        const double u = u_at(s);
        return {bezier_point(u), bezier_tangent(u)};
      }
    }
    return {};
  }

 private:
  enum class Kind { Line, Arc, Bezier };
  Vec2 bezier_point(double u) const {
    const double v = 1 - u;
    return v * v * v * ctrl_[0] + 3 * v * v * u * ctrl_[1] + 3 * v * u * u * ctrl_[2] +
           u * u * u * ctrl_[3];
  }
  Vec2 bezier_tangent(double u) const {
    const double v = 1 - u;
    const Vec2 d = 3 * v * v * (ctrl_[1] - ctrl_[0]) + 6 * v * u * (ctrl_[2] - ctrl_[1]) +
                   3 * u * u * (ctrl_[3] - ctrl_[2]);
    return d.normalized();
  }
  double u_at(double s) const {
    if (s <= 0) return 0;
    if (s >= length_) return 1;
    const auto it = std::upper_bound(table_s_.begin(), table_s_.end(), s);
    const size_t i = static_cast<size_t>(it - table_s_.begin());
    const double s0 = table_s_[i - 1], s1 = table_s_[i];
    const double f = s1 > s0 ? (s - s0) / (s1 - s0) : 0;
    return table_u_[i - 1] + f * (table_u_[i] - table_u_[i - 1]);
  }

  Kind kind_ = Kind::Line;
  Vec2 p0_ = Vec2::Zero();
  double h0_ = 0, kappa_ = 0, length_ = 0;
  std::array<Vec2, 4> ctrl_;
  std::vector<double> table_u_, table_s_;
};

// ---- map builder ----
struct Road {
  std::vector<std::vector<int64_t>> fwd, bwd;  // per lane (innermost first), ids in travel order
};

class MapBuilder {
 public:
  Lanelet& get(int64_t id) { return lanelets_[static_cast<size_t>(id - 1)]; }

  // Lanes along `ref`: n_fwd to its right travelling with it, n_bwd to its left travelling
  // against it. Boundary j of the forward lanes lies at offset base - j*w (left positive), of the
  // backward lanes at base + j*w, so lanes that share a boundary share its points bit for bit.
  // `splits` are the arc lengths where lanelets start/end (both ends included); empty: equal
  // pieces of at most kMaxLaneletLength.
  Road add_road(const Curve& ref, int n_fwd, int n_bwd, double base, std::vector<double> splits = {}) {
    const double length = ref.length();
    if (splits.empty()) {
      const double max_offset = std::abs(base) + kLaneWidth * (std::max(n_fwd, n_bwd) - 0.5);
      const double stretch = 1 + ref.max_abs_curvature() * max_offset;
      const int n = std::max(1, static_cast<int>(std::ceil(length * stretch / kMaxLaneletLength - 1e-9)));
      for (int i = 0; i <= n; ++i) splits.push_back(i == n ? length : length * i / n);
    }
    Road road;
    road.fwd.resize(static_cast<size_t>(n_fwd));
    road.bwd.resize(static_cast<size_t>(n_bwd));
    for (size_t piece = 0; piece + 1 < splits.size(); ++piece) {
      const double sa = splits[piece], sb = splits[piece + 1];
      const int n_pts = std::max(2, static_cast<int>(std::ceil((sb - sa) / kPointSpacing - 1e-9)) + 1);
      std::vector<CurvePoint> samples(static_cast<size_t>(n_pts));
      for (int k = 0; k < n_pts; ++k)
        samples[static_cast<size_t>(k)] = ref.at(k == n_pts - 1 ? sb : sa + (sb - sa) * k / (n_pts - 1));
      const double h_a = heading(samples.front().t), h_b = heading(samples.back().t);
      auto offset_line = [&](double off) {
        Polyline pl;
        pl.reserve(samples.size());
        for (const CurvePoint& cp : samples) pl.push_back(cp.p + off * left_normal(cp.t));
        return pl;
      };
      std::vector<int64_t> fwd_ids, bwd_ids;
      for (int i = 0; i < n_fwd; ++i) {
        const double ol = base - kLaneWidth * i, orr = base - kLaneWidth * (i + 1);
        fwd_ids.push_back(add(offset_line(0.5 * (ol + orr)), offset_line(ol), offset_line(orr), h_a, h_b));
      }
      for (int i = 0; i < n_bwd; ++i) {
        const double ol = base + kLaneWidth * i, orr = base + kLaneWidth * (i + 1);
        Polyline c = offset_line(0.5 * (ol + orr)), l = offset_line(ol), r = offset_line(orr);
        std::reverse(c.begin(), c.end());
        std::reverse(l.begin(), l.end());
        std::reverse(r.begin(), r.end());
        bwd_ids.push_back(add(std::move(c), std::move(l), std::move(r), h_b + kPi, h_a + kPi));
      }
      for (auto* ids : {&fwd_ids, &bwd_ids})
        for (size_t i = 0; i + 1 < ids->size(); ++i) {
          get((*ids)[i]).right_neighbors.push_back((*ids)[i + 1]);
          get((*ids)[i + 1]).left_neighbors.push_back((*ids)[i]);
        }
      for (int i = 0; i < n_fwd; ++i) {
        auto& chain = road.fwd[static_cast<size_t>(i)];
        if (!chain.empty()) link(chain.back(), fwd_ids[static_cast<size_t>(i)], true);
        chain.push_back(fwd_ids[static_cast<size_t>(i)]);
      }
      for (int i = 0; i < n_bwd; ++i) {
        auto& chain = road.bwd[static_cast<size_t>(i)];
        if (!chain.empty()) link(bwd_ids[static_cast<size_t>(i)], chain.front(), true);
        chain.insert(chain.begin(), bwd_ids[static_cast<size_t>(i)]);
      }
    }
    return road;
  }

  // b follows a. The joint's points are copied from a into b (copy_to_b) or from b into a, so
  // they are equal bit for bit.
  void link(int64_t a, int64_t b, bool copy_to_b) {
    Lanelet& la = get(a);
    Lanelet& lb = get(b);
    la.successors.push_back(b);
    lb.predecessors.push_back(a);
    if (copy_to_b) {
      lb.centerline.front() = la.centerline.back();
      lb.left_bound.front() = la.left_bound.back();
      lb.right_bound.front() = la.right_bound.back();
    } else {
      la.centerline.back() = lb.centerline.front();
      la.left_bound.back() = lb.left_bound.front();
      la.right_bound.back() = lb.right_bound.front();
    }
  }

  // A one-lane connection from the end of `from` to the start of `to`; returns its lanelets.
  std::vector<int64_t> connect(int64_t from, int64_t to) {
    const Curve c = Curve::connect(get(from).centerline.back(), h_end_[static_cast<size_t>(from - 1)],
                                   get(to).centerline.front(), h_start_[static_cast<size_t>(to - 1)]);
    const std::vector<int64_t> chain = add_road(c, 1, 0, kLaneWidth / 2).fwd[0];
    link(from, chain.front(), true);
    link(chain.back(), to, false);
    return chain;
  }

  // Every successor link must join exactly; anything else is a bug of this file.
  std::vector<Lanelet> finish() {
    for (const Lanelet& a : lanelets_)
      for (int64_t sid : a.successors) {
        const Lanelet& b = get(sid);
        const double gap = std::max({(a.centerline.back() - b.centerline.front()).norm(),
                                     (a.left_bound.back() - b.left_bound.front()).norm(),
                                     (a.right_bound.back() - b.right_bound.front()).norm()});
        if (gap > kJointTolerance)
          throw std::logic_error("synthetic: lanelet " + std::to_string(a.id) + " -> " +
                                 std::to_string(sid) + " joint gap " + std::to_string(gap));
      }
    return std::move(lanelets_);
  }

 private:
  int64_t add(Polyline c, Polyline l, Polyline r, double h_start, double h_end) {
    Lanelet ll;
    ll.id = static_cast<int64_t>(lanelets_.size()) + 1;
    ll.centerline = std::move(c);
    ll.left_bound = std::move(l);
    ll.right_bound = std::move(r);
    ll.width = kLaneWidth;
    lanelets_.push_back(std::move(ll));
    h_start_.push_back(h_start);
    h_end_.push_back(h_end);
    return lanelets_.back().id;
  }

  std::vector<Lanelet> lanelets_;
  std::vector<double> h_start_, h_end_;
};

// The lanes of one junction arm: per lane, innermost first.
struct Arm {
  bool present = false;
  std::vector<int64_t> in_last, out_first;
};

Vec2 arm_dir(int a) { return dir(a * kPi / 2); }  // arms 0..3: east, north, west, south

// Inner lane: straight and left; outer lane: straight and right (right-hand traffic).
void add_junction(MapBuilder& b, const Vec2& centre, const std::array<Arm, 4>& arms) {
  const double J = kJunctionHalfSize;
  for (int a = 0; a < 4; ++a) {
    if (!arms[a].present) continue;
    for (int t = 1; t <= 3; ++t) {
      const int to = (a + t) % 4;
      if (!arms[to].present) continue;
      const Arm &in = arms[a], &out = arms[to];
      if (t == 2) {  // straight: a two-lane road through the junction
        const Road r = b.add_road(Curve::line(centre + J * arm_dir(a), centre - J * arm_dir(a)),
                                  static_cast<int>(in.in_last.size()), 0, 0.0);
        for (size_t i = 0; i < r.fwd.size(); ++i) {
          b.link(in.in_last[i], r.fwd[i].front(), true);
          b.link(r.fwd[i].back(), out.out_first[i], false);
        }
      } else if (t == 1) {  // right turn
        b.connect(in.in_last.back(), out.out_first.back());
      } else {  // left turn
        b.connect(in.in_last.front(), out.out_first.front());
      }
    }
  }
}

// A two-way road from a junction outwards: forward lanes leave the junction.
void attach_arm_road(const Road& r, Arm& arm, bool road_leaves_junction) {
  arm.present = true;
  const auto& out = road_leaves_junction ? r.fwd : r.bwd;
  const auto& in = road_leaves_junction ? r.bwd : r.fwd;
  for (const auto& chain : out) arm.out_first.push_back(chain.front());
  for (const auto& chain : in) arm.in_last.push_back(chain.back());
}

std::vector<Lanelet> build_junction_layout(bool tee) {
  MapBuilder b;
  std::array<Arm, 4> arms;
  for (int a = 0; a < 4; ++a) {
    if (tee && a == 1) continue;  // the T has no northern arm
    const Vec2 u = arm_dir(a);
    const Road r = b.add_road(Curve::line(kJunctionHalfSize * u, (kJunctionHalfSize + kArmLength) * u), 2, 2, 0.0);
    attach_arm_road(r, arms[a], true);
  }
  add_junction(b, Vec2::Zero(), arms);
  return b.finish();
}

std::vector<Lanelet> build_straight() {
  MapBuilder b;
  b.add_road(Curve::line(Vec2(0, 0), Vec2(200, 0)), 3, 3, 0.0);
  return b.finish();
}

std::vector<Lanelet> build_curve() {
  MapBuilder b;
  const double radius = 30.0, angle = 2 * kPi / 3;  // of the reference (inner road edge)
  const double straight = 100.0;
  const Curve lead = Curve::line(Vec2(0, 0), Vec2(straight, 0));
  const Curve bend = Curve::arc(Vec2(straight, 0), 0.0, 1.0 / radius, radius * angle);
  const CurvePoint end = bend.at(bend.length());
  const Curve tail = Curve::line(end.p, end.p + straight * end.t);
  const Road r1 = b.add_road(lead, 2, 0, 0.0), r2 = b.add_road(bend, 2, 0, 0.0), r3 = b.add_road(tail, 2, 0, 0.0);
  for (size_t i = 0; i < 2; ++i) {
    b.link(r1.fwd[i].back(), r2.fwd[i].front(), true);
    b.link(r2.fwd[i].back(), r3.fwd[i].front(), true);
  }
  return b.finish();
}

std::vector<Lanelet> build_merge() {
  MapBuilder b;
  const Road road = b.add_road(Curve::line(Vec2(0, 0), Vec2(200, 0)), 2, 0, 0.0);  // pieces of 40 m
  const double ramp_y = -kLaneWidth * 1.5 - 20.0;
  const Road ramp = b.add_road(Curve::line(Vec2(20, ramp_y), Vec2(50, ramp_y)), 1, 0, kLaneWidth / 2);
  b.connect(ramp.fwd[0].back(), road.fwd[1][3]);  // joins the right lane at x = 120
  return b.finish();
}

std::vector<Lanelet> build_roundabout() {
  MapBuilder b;
  const double ring_radius = 22.0, delta = kPi / 6, arm_start = 42.0, arm_length = 50.0;
  // Ring (counter-clockwise) from arm 0's exit point; lanelets end at every exit and entry.
  const double phi0 = -delta;
  const Curve ring = Curve::arc(ring_radius * dir(phi0), phi0 + kPi / 2, 1.0 / ring_radius, 2 * kPi * ring_radius);
  std::vector<double> splits;
  for (int a = 0; a < 4; ++a) {
    splits.push_back(ring_radius * (a * kPi / 2));              // exit of arm a
    splits.push_back(ring_radius * (a * kPi / 2 + 2 * delta));  // entry of arm a
  }
  splits.push_back(ring.length());
  const std::vector<int64_t> ring_ids = b.add_road(ring, 1, 0, kLaneWidth / 2, splits).fwd[0];
  b.link(ring_ids.back(), ring_ids.front(), false);
  for (int a = 0; a < 4; ++a) {
    const Vec2 u = arm_dir(a);
    const Road r = b.add_road(Curve::line(arm_start * u, (arm_start + arm_length) * u), 1, 1, 0.0);
    b.connect(ring_ids[static_cast<size_t>((2 * a + 7) % 8)], r.fwd[0].front());  // exit
    b.connect(r.bwd[0].back(), ring_ids[static_cast<size_t>(2 * a + 1)]);          // entry
  }
  return b.finish();
}

std::vector<Lanelet> build_grid(int bx, int by) {
  MapBuilder b;
  const double J = kJunctionHalfSize, spacing = 2 * J + kGridRoadLength;
  std::vector<std::array<Arm, 4>> arms(static_cast<size_t>(bx * by));
  auto centre = [&](int i, int j) { return Vec2(i * spacing, j * spacing); };
  auto at = [&](int i, int j) -> std::array<Arm, 4>& { return arms[static_cast<size_t>(j * bx + i)]; };
  for (int j = 0; j < by; ++j)
    for (int i = 0; i < bx; ++i)
      for (int a = 0; a < 4; ++a) {
        const Vec2 u = arm_dir(a);
        const int ni = i + (a == 0) - (a == 2), nj = j + (a == 1) - (a == 3);
        const bool inside = ni >= 0 && ni < bx && nj >= 0 && nj < by;
        if (inside && (a == 2 || a == 3)) continue;  // built from the other junction
        const Vec2 start = centre(i, j) + J * u;
        const Vec2 end = inside ? Vec2(centre(ni, nj) - J * u) : Vec2(start + kGridRoadLength * u);
        const Road r = b.add_road(Curve::line(start, end), 2, 2, 0.0);
        attach_arm_road(r, at(i, j)[static_cast<size_t>(a)], true);
        if (inside) attach_arm_road(r, at(ni, nj)[static_cast<size_t>((a + 2) % 4)], false);
      }
  for (int j = 0; j < by; ++j)
    for (int i = 0; i < bx; ++i) add_junction(b, centre(i, j), at(i, j));
  return b.finish();
}

// ---- agents ----
// A polyline path with arc length, smooth vertex tangents and vertex curvature.
struct AgentPath {
  std::vector<Vec2> p, t;
  std::vector<double> s, kappa;

  void finalize() {
    const size_t n = p.size();
    s.assign(n, 0.0);
    for (size_t i = 1; i < n; ++i) s[i] = s[i - 1] + (p[i] - p[i - 1]).norm();
    t.assign(n, Vec2(1, 0));
    kappa.assign(n, 0.0);
    for (size_t i = 0; i < n; ++i) {
      const Vec2 d = p[std::min(i + 1, n - 1)] - p[i > 0 ? i - 1 : 0];
      if (d.norm() > 1e-12) t[i] = d.normalized();
      if (i > 0 && i + 1 < n) {
        const Vec2 d0 = p[i] - p[i - 1], d1 = p[i + 1] - p[i];
        const double l = 0.5 * (d0.norm() + d1.norm());
        if (l > 1e-9) kappa[i] = wrap(heading(d1) - heading(d0)) / l;
      }
    }
  }
  double length() const { return s.back(); }
  size_t segment(double q) const {
    const auto it = std::upper_bound(s.begin(), s.end(), q);
    const size_t i = static_cast<size_t>(std::max<std::ptrdiff_t>(1, it - s.begin()));
    return std::min(i, s.size() - 1) - 1;
  }
  void eval(double q, Vec2& pos, Vec2& tan) const {
    const size_t i = segment(q);
    const double len = s[i + 1] - s[i];
    const double f = len > 0 ? std::clamp((q - s[i]) / len, 0.0, 1.0) : 0.0;
    pos = p[i] + f * (p[i + 1] - p[i]);
    tan = ((1 - f) * t[i] + f * t[i + 1]).normalized();
  }
  // The path from arc length q0 on (q0 becomes 0).
  AgentPath from(double q0) const {
    AgentPath out;
    Vec2 pos, tan;
    eval(q0, pos, tan);
    out.p.push_back(pos);
    for (size_t i = segment(q0) + 1; i < p.size(); ++i)
      if (s[i] > q0 + 1e-6) out.p.push_back(p[i]);
    if (out.p.size() < 2) out.p.push_back(pos + 1e-3 * tan);
    out.finalize();
    return out;
  }
};

// Speeds at the path's vertices: cruise, curve limit sqrt(a_lat/|kappa|), then the braking
// (backward) and acceleration (forward) limits; constant acceleration between vertices.
struct Profile {
  std::vector<double> v, t;  // per vertex; t from the agent's start
};

Profile speed_profile(const AgentPath& path, double cruise, double v_init, double accel, double decel) {
  const size_t n = path.p.size();
  Profile pr;
  pr.v.resize(n);
  for (size_t i = 0; i < n; ++i)
    pr.v[i] = std::min(cruise, std::sqrt(kLateralAccel / std::max(std::abs(path.kappa[i]), 1e-9)));
  for (size_t i = n - 1; i-- > 0;)
    pr.v[i] = std::min(pr.v[i], std::sqrt(pr.v[i + 1] * pr.v[i + 1] + 2 * decel * (path.s[i + 1] - path.s[i])));
  pr.v[0] = std::min(pr.v[0], v_init);
  for (size_t i = 0; i + 1 < n; ++i)
    pr.v[i + 1] = std::min(pr.v[i + 1], std::sqrt(pr.v[i] * pr.v[i] + 2 * accel * (path.s[i + 1] - path.s[i])));
  pr.t.assign(n, 0.0);
  for (size_t i = 0; i + 1 < n; ++i)
    pr.t[i + 1] = pr.t[i] + 2 * (path.s[i + 1] - path.s[i]) / (pr.v[i] + pr.v[i + 1]);
  return pr;
}

// Arc length and speed at time tau after the start (tau within the profile).
void profile_at(const AgentPath& path, const Profile& pr, double tau, double& s, double& v) {
  const auto it = std::upper_bound(pr.t.begin(), pr.t.end(), tau);
  const size_t i = std::min(static_cast<size_t>(std::max<std::ptrdiff_t>(1, it - pr.t.begin())), pr.t.size() - 1) - 1;
  const double seg_t = pr.t[i + 1] - pr.t[i];
  const double a = seg_t > 0 ? (pr.v[i + 1] - pr.v[i]) / seg_t : 0.0;
  const double dt = std::clamp(tau - pr.t[i], 0.0, seg_t);
  s = std::min(path.s[i] + pr.v[i] * dt + 0.5 * a * dt * dt, path.s[i + 1]);
  v = pr.v[i] + a * dt;
}

// Noise-free samples of an agent on the common time grid; index k <-> t = k*dt.
struct Track {
  int k_first = 0;
  std::vector<Vec2> pos, tan;
  std::vector<double> speed;
  double length = 4.5, width = 1.8;
  int k_last() const { return k_first + static_cast<int>(pos.size()) - 1; }
};

class AgentPlacer {
 public:
  AgentPlacer(const std::vector<Lanelet>& lanelets, const Options& opt, Rng& rng)
      : L_(lanelets), opt_(opt), rng_(rng) {
    num_steps_ = static_cast<int>(std::llround(opt.duration / opt.dt)) + 1;
    for (size_t i = 0; i < L_.size(); ++i) {
      index_[L_[i].id] = i;
      double len = 0;
      for (size_t k = 1; k < L_[i].centerline.size(); ++k) len += (L_[i].centerline[k] - L_[i].centerline[k - 1]).norm();
      length_.push_back(len);
      total_length_ += len;
      if (L_[i].predecessors.empty()) entries_.push_back(i);
      if (L_[i].right_neighbors.empty()) outer_.push_back(i);
    }
  }

  bool place_vehicle() {
    // Drawn once per agent, so that spawn rejections do not bias the share of late starters.
    bool late = opt_.duration > 2.0 && rng_.uniform() < kLateStartProb && !entries_.empty();
    int k_start = late ? static_cast<int>(std::floor(rng_.uniform(0.1, 0.6) * (num_steps_ - 1))) : 0;
    int k_end = num_steps_ - 1;
    if (rng_.uniform() < kEarlyLeaveProb)
      k_end = std::max(k_start + 1, static_cast<int>(std::floor(rng_.uniform(0.5, 1.0) * (num_steps_ - 1))));
    for (int attempt = 0; attempt < kSpawnAttempts; ++attempt) {
      if (late && attempt == kSpawnAttempts / 2) late = false, k_start = 0;  // the entries are busy
      const double cruise = rng_.uniform(kCruiseMin, kCruiseMax);
      const double accel = rng_.uniform(kAccelMin, kAccelMax), decel = rng_.uniform(kDecelMin, kDecelMax);
      const double v_init = cruise * rng_.uniform(0.7, 1.0);
      Track tr;
      tr.length = rng_.uniform(4.2, 5.0);
      tr.width = rng_.uniform(1.7, 2.0);
      // Start: on an entry lanelet for late starters, else anywhere (by length); of a few tries
      // the longest path, so that most agents stay for the whole duration.
      const double needed = cruise * (k_end - k_start) * opt_.dt + 10.0;
      AgentPath best;
      double best_len = -1;
      for (int tries = 0; tries < 8 && best_len < needed; ++tries) {
        size_t start;
        double s0;
        if (late) {
          start = entries_[rng_.index(entries_.size())];
          s0 = rng_.uniform(0.0, std::min(2.0, 0.5 * length_[start]));
        } else {
          start = pick_by_length();
          s0 = rng_.uniform(0.0, length_[start]);
        }
        const AgentPath p = lane_path(start, s0 + needed).from(s0);
        if (p.length() > best_len) {
          best_len = p.length();
          best = p;
        }
      }
      if (best_len < 1.0) continue;
      // Catching up with a leader on the same lane: cruise a little below its speed and retry
      // (a poor man's car following; no overtaking through other agents).
      double v_cruise = cruise;
      for (int follow = 0; follow < 3; ++follow) {
        const Profile pr = speed_profile(best, v_cruise, std::min(v_init, v_cruise), accel, decel);
        tr.pos.clear();
        tr.tan.clear();
        tr.speed.clear();
        sample(best, pr, k_start, k_end, tr);
        if (tr.pos.size() < 2) break;
        const Conflict c = conflicts(tr);
        if (!c.hit) {
          tracks_.push_back(std::move(tr));
          classes_.push_back(AgentClass::Vehicle);
          return true;
        }
        if (!(c.leader_speed * 0.9 >= kCruiseMin)) break;
        v_cruise = std::min(v_cruise, 0.9 * c.leader_speed);
      }
    }
    return false;
  }

  // Walks beside an outer lane at constant speed (no conflict checks: cheap by design).
  bool place_pedestrian() {
    if (outer_.empty()) return false;
    const size_t start = outer_[rng_.index(outer_.size())];
    const double speed = rng_.uniform(kPedSpeedMin, kPedSpeedMax);
    const double s0 = rng_.uniform(0.0, length_[start]);
    const AgentPath lane = lane_path(start, s0 + speed * opt_.duration + 5.0).from(s0);
    AgentPath side;
    const double offset = 0.5 * kLaneWidth + kPedestrianOffset;
    for (size_t i = 0; i < lane.p.size(); ++i) side.p.push_back(lane.p[i] - offset * left_normal(lane.t[i]));
    side.finalize();
    const Profile pr = speed_profile(side, speed, speed, kAccelMax, kDecelMax);
    Track tr;
    tr.length = tr.width = 0.5;
    sample(side, pr, 0, num_steps_ - 1, tr);
    if (tr.pos.size() < 2) return false;
    tracks_.push_back(std::move(tr));
    classes_.push_back(AgentClass::Pedestrian);
    return true;
  }

  std::vector<Agent> agents() {
    std::vector<Agent> out;
    for (size_t i = 0; i < tracks_.size(); ++i) {
      const Track& tr = tracks_[i];
      Agent a;
      a.id = static_cast<int64_t>(i) + 1;
      a.cls = classes_[i];
      a.length = tr.length;
      a.width = tr.width;
      for (size_t k = 0; k < tr.pos.size(); ++k) {
        AgentState st;
        st.t = (tr.k_first + static_cast<int>(k)) * opt_.dt;
        st.x = tr.pos[k].x() + opt_.position_noise * rng_.normal();
        st.y = tr.pos[k].y() + opt_.position_noise * rng_.normal();
        st.yaw = heading(tr.tan[k]);
        st.vx = tr.speed[k] * tr.tan[k].x();
        st.vy = tr.speed[k] * tr.tan[k].y();
        a.history.push_back(st);
      }
      out.push_back(std::move(a));
    }
    return out;
  }

 private:
  size_t pick_by_length() {
    double r = rng_.uniform(0.0, total_length_);
    for (size_t i = 0; i < length_.size(); ++i) {
      if (r < length_[i]) return i;
      r -= length_[i];
    }
    return length_.size() - 1;
  }

  // Centrelines of a random successor chain from lanelet `start` until `min_length` or a dead end.
  AgentPath lane_path(size_t start, double min_length) {
    AgentPath p;
    size_t cur = start;
    double len = 0;
    for (int hops = 0; hops < 100; ++hops) {
      const Polyline& c = L_[cur].centerline;
      for (size_t k = p.p.empty() ? 0 : 1; k < c.size(); ++k) p.p.push_back(c[k]);
      len += length_[cur];
      const auto& succ = L_[cur].successors;
      if (len >= min_length || succ.empty()) break;
      const auto it = index_.find(succ[rng_.index(succ.size())]);
      if (it == index_.end()) break;
      cur = it->second;
    }
    p.finalize();
    return p;
  }

  void sample(const AgentPath& path, const Profile& pr, int k_start, int k_end, Track& tr) const {
    tr.k_first = k_start;
    for (int k = k_start; k <= k_end; ++k) {
      const double tau = (k - k_start) * opt_.dt;
      if (tau > pr.t.back() + 1e-9) break;  // reached the end of its path: leaves the scene
      double s, v;
      profile_at(path, pr, tau, s, v);
      Vec2 pos, tan;
      path.eval(s, pos, tan);
      tr.pos.push_back(pos);
      tr.tan.push_back(tan);
      tr.speed.push_back(v);
    }
  }

  struct Conflict {
    bool hit = false;
    double leader_speed = std::numeric_limits<double>::quiet_NaN();  // set when `a` runs into it from behind
  };
  // Same lane and too close (kSpawnGap at either agent's first step, kFollowGap later), or crossing.
  Conflict conflicts(const Track& a) const {
    for (size_t j = 0; j < tracks_.size(); ++j) {
      if (classes_[j] != AgentClass::Vehicle) continue;
      const Track& b = tracks_[j];
      const int k0 = std::max(a.k_first, b.k_first), k1 = std::min(a.k_last(), b.k_last());
      for (int k = k0; k <= k1; ++k) {
        const size_t ia = static_cast<size_t>(k - a.k_first), ib = static_cast<size_t>(k - b.k_first);
        const Vec2 &ta = a.tan[ia], &tb = b.tan[ib];
        const Vec2 d = b.pos[ib] - a.pos[ia];
        const bool spawn = k == a.k_first || k == b.k_first;
        const double gap = (spawn ? kSpawnGap : kFollowGap) + 0.5 * (a.length + b.length);
        Conflict c;
        c.hit = d.norm() < 0.5 * (a.width + b.width) + 1.0;
        // Checked in both agents' frames: on curves they differ.
        if (ta.dot(tb) > std::cos(kPi / 4))
          for (const Vec2* t : {&ta, &tb})
            if (std::abs(d.dot(left_normal(*t))) < kSameLaneLateral && std::abs(d.dot(*t)) < gap) c.hit = true;
        if (!c.hit) continue;
        if (!spawn && d.dot(ta) > 0 && ta.dot(tb) > std::cos(kPi / 4)) c.leader_speed = b.speed[ib];
        return c;
      }
    }
    return {};
  }

  const std::vector<Lanelet>& L_;
  const Options& opt_;
  Rng& rng_;
  int num_steps_ = 0;
  std::unordered_map<int64_t, size_t> index_;
  std::vector<double> length_;
  double total_length_ = 0;
  std::vector<size_t> entries_, outer_;
  std::vector<Track> tracks_;
  std::vector<AgentClass> classes_;
};

void check_options(const Options& opt) {
  auto fail = [](const std::string& what) { throw InputError("synthetic::Options: " + what); };
  if (opt.num_agents < 0) fail("num_agents must be >= 0, got " + std::to_string(opt.num_agents));
  if (opt.num_pedestrians < 0) fail("num_pedestrians must be >= 0, got " + std::to_string(opt.num_pedestrians));
  if (!(opt.dt > 0)) fail("dt must be > 0, got " + std::to_string(opt.dt));
  if (!(opt.duration >= opt.dt)) fail("duration must be >= dt, got " + std::to_string(opt.duration));
  if (!(opt.position_noise >= 0)) fail("position_noise must be >= 0, got " + std::to_string(opt.position_noise));
  if (!(opt.current_time >= 0 && opt.current_time <= opt.duration))
    fail("current_time must lie in [0, duration], got " + std::to_string(opt.current_time));
}

Scene populate(std::vector<Lanelet> lanelets, const Options& opt) {
  Rng rng(opt.seed);
  Scene scene;
  {
    AgentPlacer placer(lanelets, opt, rng);
    for (int i = 0; i < opt.num_agents; ++i) placer.place_vehicle();
    for (int i = 0; i < opt.num_pedestrians; ++i) placer.place_pedestrian();
    scene.agents = placer.agents();
  }
  scene.lanelets = std::move(lanelets);
  scene.current_time = opt.current_time;
  return scene;
}

}  // namespace

const char* to_string(Layout l) {
  switch (l) {
    case Layout::StraightRoad: return "straight";
    case Layout::Curve: return "curve";
    case Layout::Intersection4: return "intersection4";
    case Layout::IntersectionT: return "intersection_t";
    case Layout::Merge: return "merge";
    case Layout::Roundabout: return "roundabout";
  }
  return "unknown";
}

Layout layout_from_string(const std::string& s) {
  for (Layout l : {Layout::StraightRoad, Layout::Curve, Layout::Intersection4, Layout::IntersectionT,
                   Layout::Merge, Layout::Roundabout})
    if (s == to_string(l)) return l;
  throw InputError("unknown synthetic layout '" + s +
                   "' (expected straight, curve, intersection4, intersection_t, merge or roundabout)");
}

Scene generate(const Options& opt) {
  check_options(opt);
  std::vector<Lanelet> lanelets;
  switch (opt.layout) {
    case Layout::StraightRoad: lanelets = build_straight(); break;
    case Layout::Curve: lanelets = build_curve(); break;
    case Layout::Intersection4: lanelets = build_junction_layout(false); break;
    case Layout::IntersectionT: lanelets = build_junction_layout(true); break;
    case Layout::Merge: lanelets = build_merge(); break;
    case Layout::Roundabout: lanelets = build_roundabout(); break;
  }
  return populate(std::move(lanelets), opt);
}

Scene generate_grid(int blocks_x, int blocks_y, const Options& opt) {
  check_options(opt);
  if (blocks_x < 1 || blocks_y < 1)
    throw InputError("synthetic::generate_grid: blocks must be >= 1, got " + std::to_string(blocks_x) +
                     " x " + std::to_string(blocks_y));
  return populate(build_grid(blocks_x, blocks_y), opt);
}

Scene generate_grid(int blocks_x, int blocks_y, int num_agents, uint64_t seed) {
  Options opt;
  opt.num_agents = num_agents;
  opt.seed = seed;
  return generate_grid(blocks_x, blocks_y, opt);
}

// ---- writers ----
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

File open_for_writing(const std::string& path) {
  File f(std::fopen(path.c_str(), "w"));
  if (!f) throw Error("cannot open '" + path + "' for writing");
  return f;
}

void close_checked(File f, const std::string& path) {
  const bool bad = std::ferror(f.get()) != 0;
  if (std::fclose(f.release()) != 0 || bad) throw Error("writing '" + path + "' failed");
}

// Nodes closer than this are one node: the joints of successive lanelets and the shared
// boundaries of neighbours become shared node ids, as lanelet2 needs for its connectivity.
constexpr double kNodeMergeTolerance = 1e-6;
constexpr double kNodeCell = 1e-3;

class NodeTable {
 public:
  size_t add(const Vec2& p) {
    const int64_t cx = static_cast<int64_t>(std::floor(p.x() / kNodeCell));
    const int64_t cy = static_cast<int64_t>(std::floor(p.y() / kNodeCell));
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy) {
        const auto it = cells_.find(key(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (size_t n : it->second)
          if ((points_[n] - p).norm() <= kNodeMergeTolerance) return n;
      }
    points_.push_back(p);
    cells_[key(cx, cy)].push_back(points_.size() - 1);
    return points_.size() - 1;
  }
  const std::vector<Vec2>& points() const { return points_; }

 private:
  static uint64_t key(int64_t x, int64_t y) {
    return (static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull) ^ static_cast<uint64_t>(y);
  }
  std::vector<Vec2> points_;
  std::unordered_map<uint64_t, std::vector<size_t>> cells_;
};

// The bounds of each lanelet, in order: its own, or offset from its centerline by half its width.
// Every lanelet is checked first, so that a bad one leaves no half-written file.
std::vector<std::pair<Polyline, Polyline>> lanelet_bounds(const std::vector<Lanelet>& lanelets) {
  std::vector<std::pair<Polyline, Polyline>> bounds;
  std::unordered_map<int64_t, int> seen;
  for (const Lanelet& l : lanelets) {
    const std::string name = "write_lanelet2_osm: lanelet " + std::to_string(l.id);
    if (l.id <= 0) throw InputError(name + ": id must be positive");
    if (seen[l.id]++) throw InputError(name + ": duplicate id");
    if (l.left_bound.size() >= 2 && l.right_bound.size() >= 2) {
      bounds.emplace_back(l.left_bound, l.right_bound);
      continue;
    }
    if (l.centerline.size() < 2 || !(l.width > 0))
      throw InputError(name + ": needs left and right bounds (>= 2 points each), or a centerline and a width");
    Polyline left, right;
    for (size_t i = 0; i < l.centerline.size(); ++i) {
      const Vec2 d = l.centerline[std::min(i + 1, l.centerline.size() - 1)] - l.centerline[i > 0 ? i - 1 : 0];
      if (d.norm() < 1e-12) throw InputError(name + ": repeated centerline points");
      const Vec2 n = left_normal(d.normalized());
      left.push_back(l.centerline[i] + 0.5 * l.width * n);
      right.push_back(l.centerline[i] - 0.5 * l.width * n);
    }
    bounds.emplace_back(std::move(left), std::move(right));
  }
  return bounds;
}

// Bounds as OSM ways over shared nodes: equal node sequences are one way, so that neighbouring
// lanelets share their boundary (how lanelet2 finds neighbours).
struct OsmWays {
  NodeTable nodes;
  std::vector<std::vector<size_t>> ways;            // node indices
  std::vector<int> uses;                            // per way: lanelets bounded by it
  std::vector<std::pair<size_t, size_t>> members;   // per lanelet: left way, right way
};

OsmWays shared_ways(const std::vector<std::pair<Polyline, Polyline>>& bounds) {
  OsmWays out;
  std::map<std::vector<size_t>, size_t> way_index;
  for (const auto& [left, right] : bounds) {
    size_t w[2];
    for (int side = 0; side < 2; ++side) {
      std::vector<size_t> seq;
      for (const Vec2& p : side == 0 ? left : right) {
        const size_t n = out.nodes.add(p);
        if (seq.empty() || seq.back() != n) seq.push_back(n);
      }
      auto [it, inserted] = way_index.emplace(seq, out.ways.size());
      if (inserted) {
        out.ways.push_back(seq);
        out.uses.push_back(0);
      }
      w[side] = it->second;
      ++out.uses[w[side]];
    }
    out.members.emplace_back(w[0], w[1]);
  }
  return out;
}

}  // namespace

void write_lanelet2_osm(const std::string& path, const std::vector<Lanelet>& lanelets) {
  const OsmWays osm = shared_ways(lanelet_bounds(lanelets));
  int64_t max_id = 0;
  for (const Lanelet& l : lanelets) max_id = std::max(max_id, l.id);
  // One id space for all primitives (lanelet2 expects it): lanelets keep their ids, nodes and
  // ways follow after the largest.
  const int64_t node_base = max_id + 1;
  const int64_t way_base = node_base + static_cast<int64_t>(osm.nodes.points().size());
  const geo::UtmLocalProjector projector(geo::LatLon{0.0, 0.0});

  File f = open_for_writing(path);
  std::FILE* out = f.get();
  std::fprintf(out, "<?xml version=\"1.0\"?>\n<osm version=\"0.6\" generator=\"gohome_synthetic\">\n");
  for (size_t i = 0; i < osm.nodes.points().size(); ++i) {
    const geo::LatLon ll = projector.inverse(osm.nodes.points()[i]);
    std::fprintf(out, "  <node id=\"%lld\" visible=\"true\" version=\"1\" lat=\"%.12f\" lon=\"%.12f\" />\n",
                 static_cast<long long>(node_base + static_cast<int64_t>(i)), ll.lat, ll.lon);
  }
  for (size_t w = 0; w < osm.ways.size(); ++w) {
    std::fprintf(out, "  <way id=\"%lld\" visible=\"true\" version=\"1\">\n",
                 static_cast<long long>(way_base + static_cast<int64_t>(w)));
    for (size_t n : osm.ways[w])
      std::fprintf(out, "    <nd ref=\"%lld\" />\n", static_cast<long long>(node_base + static_cast<int64_t>(n)));
    // A boundary two lanelets share separates same-direction lanes: dashed (lane change allowed).
    std::fprintf(out, "    <tag k=\"subtype\" v=\"%s\" />\n    <tag k=\"type\" v=\"line_thin\" />\n  </way>\n",
                 osm.uses[w] > 1 ? "dashed" : "solid");
  }
  for (size_t i = 0; i < lanelets.size(); ++i) {
    std::fprintf(out, "  <relation id=\"%lld\" visible=\"true\" version=\"1\">\n", static_cast<long long>(lanelets[i].id));
    std::fprintf(out, "    <member type=\"way\" ref=\"%lld\" role=\"left\" />\n",
                 static_cast<long long>(way_base + static_cast<int64_t>(osm.members[i].first)));
    std::fprintf(out, "    <member type=\"way\" ref=\"%lld\" role=\"right\" />\n",
                 static_cast<long long>(way_base + static_cast<int64_t>(osm.members[i].second)));
    std::fprintf(out,
                 "    <tag k=\"location\" v=\"urban\" />\n    <tag k=\"one_way\" v=\"yes\" />\n"
                 "    <tag k=\"subtype\" v=\"road\" />\n    <tag k=\"type\" v=\"lanelet\" />\n  </relation>\n");
  }
  std::fprintf(out, "</osm>\n");
  close_checked(std::move(f), path);
}

void write_interaction_csv(const std::string& path, const std::vector<Agent>& agents) {
  constexpr double kFrameSeconds = 0.1;  // INTERACTION records at 10 Hz
  std::vector<const Agent*> order;
  for (const Agent& a : agents) order.push_back(&a);
  std::stable_sort(order.begin(), order.end(), [](const Agent* a, const Agent* b) { return a->id < b->id; });
  for (size_t i = 1; i < order.size(); ++i)
    if (order[i]->id == order[i - 1]->id)
      throw InputError("write_interaction_csv: duplicate agent id " + std::to_string(order[i]->id));
  // Frames first (validation), then the file.
  std::vector<std::vector<std::pair<long long, const AgentState*>>> rows(order.size());
  for (size_t i = 0; i < order.size(); ++i) {
    long long last = 0;
    for (const AgentState& st : order[i]->history) {
      if (!st.valid) continue;
      const long long frame = std::llround(st.t / kFrameSeconds) + 1;
      if (frame < 1 || std::abs(st.t - (frame - 1) * kFrameSeconds) > 1e-3)
        throw InputError("write_interaction_csv: agent " + std::to_string(order[i]->id) + ": time " +
                         std::to_string(st.t) + " s is not a non-negative multiple of 0.1 s");
      if (frame <= last)
        throw InputError("write_interaction_csv: agent " + std::to_string(order[i]->id) +
                         ": states not in increasing frame order at t=" + std::to_string(st.t));
      last = frame;
      rows[i].emplace_back(frame, &st);
    }
  }
  File f = open_for_writing(path);
  std::FILE* out = f.get();
  std::fprintf(out, "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n");
  for (size_t i = 0; i < order.size(); ++i) {
    const Agent& a = *order[i];
    const bool car = a.cls == AgentClass::Vehicle || a.cls == AgentClass::Bus || a.cls == AgentClass::Truck;
    for (const auto& [frame, st] : rows[i])
      std::fprintf(out, "%lld,%lld,%lld,%s,%.3f,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f\n", static_cast<long long>(a.id),
                   frame, frame * 100, car ? "car" : "pedestrian/bicycle", st->x, st->y, st->vx, st->vy,
                   st->yaw, a.length, a.width);
  }
  close_checked(std::move(f), path);
}

}  // namespace gohome::synthetic
