// MissRate greedy sampler on the heatmap's sparse support (docs/architecture.md, "Sampler").
#include "gohome/sampler.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "gohome/errors.hpp"

namespace gohome {

namespace {

// Squared pixel distances up to (radius/resolution)^2 + this are inside the disk: absorbs the
// rounding of the ratio so that a centre at exactly the radius is counted.
constexpr double kDiskEpsilon = 1e-9;

template <typename Span>
void disk_spans(double radius_px, std::vector<Span>& out) {
  out.clear();
  const double limit = radius_px * radius_px + kDiskEpsilon;
  const int reach = static_cast<int>(std::floor(radius_px)) + 1;
  for (int dr = -reach; dr <= reach; ++dr) {
    int half = -1;  // largest dc with dr^2 + dc^2 inside
    while (static_cast<double>(dr * dr + (half + 1) * (half + 1)) <= limit) ++half;
    if (half >= 0) out.push_back({dr, -half, half});
  }
}

}  // namespace

GreedySampler::GreedySampler(double radius, int mean_shift_steps)
    : radius_(radius), mean_shift_steps_(mean_shift_steps) {
  if (!(radius >= 0) || !std::isfinite(radius))
    throw InputError("GreedySampler: radius must be finite and >= 0, got " + std::to_string(radius));
  if (mean_shift_steps < 0)
    throw InputError("GreedySampler: mean_shift_steps must be >= 0, got " + std::to_string(mean_shift_steps));
}

bool GreedySampler::mean_shift(const Heatmap& heatmap, EndPoint& e) const {
  // Reads the dense values: by the Heatmap contract they are zero off the support.
  const HeatmapGeometry& g = heatmap.geometry;
  // In pixel units, relative to pixel (0, 0)'s centre.
  const double px = (e.x - g.origin_x) / g.resolution - 0.5, py = (e.y - g.origin_y) / g.resolution - 0.5;
  const double r = radius_ / g.resolution, limit = r * r + kDiskEpsilon;
  const int r0 = std::max(static_cast<int>(std::ceil(py - r - 1e-6)), 0);
  const int r1 = std::min(static_cast<int>(std::floor(py + r + 1e-6)), g.rows - 1);
  double sum_w = 0, sum_x = 0, sum_y = 0;
  for (int row = r0; row <= r1; ++row) {
    const double dy = row - py, left = limit - dy * dy;
    if (left < 0) continue;
    const double half = std::sqrt(left);
    const int c0 = std::max(static_cast<int>(std::ceil(px - half - 1e-6)), 0);
    const int c1 = std::min(static_cast<int>(std::floor(px + half + 1e-6)), g.cols - 1);
    const float* line = &heatmap.values[static_cast<size_t>(row) * g.cols];
    for (int col = c0; col <= c1; ++col) {
      const double dx = col - px, w = line[col];
      if (!(w > 0) || dx * dx + dy * dy > limit) continue;  // the exact test at the edges
      sum_w += w;
      sum_x += w * col;
      sum_y += w * row;
    }
  }
  if (!(sum_w > 0)) return false;
  e.x = g.origin_x + (sum_x / sum_w + 0.5) * g.resolution;
  e.y = g.origin_y + (sum_y / sum_w + 0.5) * g.resolution;
  return true;
}

void GreedySampler::prepare(const HeatmapGeometry& g) {
  if (g.rows == prepared_.rows && g.cols == prepared_.cols && g.resolution == prepared_.resolution)
    return;
  const size_t n = static_cast<size_t>(g.rows) * static_cast<size_t>(g.cols);
  // Sized for the whole image once, so that no support size needs a later allocation.
  work_.assign(n, 0.f);
  slot_of_pixel_.assign(n, -1);
  score_.assign(n, 0.0);
  cand_pixel_.assign(n, -1);
  row_lo_.assign(g.rows, g.cols);
  row_hi_.assign(g.rows, -1);
  prefix_.assign(static_cast<size_t>(g.rows) * (g.cols + 1), 0.0);
  disk_spans(radius_ / g.resolution, disk_);
  disk_spans(2.0 * radius_ / g.resolution, disk2_);
  prepared_ = g;
}

double GreedySampler::disk_score(int row, int col) const {
  const int rows = prepared_.rows, cols = prepared_.cols;
  double sum = 0;
  for (const Span& s : disk_) {
    const int r = row + s.dr;
    if (r < 0 || r >= rows) continue;
    const int c0 = std::max(col + s.dc0, 0), c1 = std::min(col + s.dc1, cols - 1);
    const float* line = &work_[static_cast<size_t>(r) * cols];
    float row_sum = 0.f;  // at most 2r/res + 1 values: float is exact enough, and vectorises
    for (int c = c0; c <= c1; ++c) row_sum += line[c];
    sum += row_sum;
  }
  return sum;
}

double GreedySampler::prefix_disk_score(int row, int col) const {
  const int rows = prepared_.rows, cols = prepared_.cols;
  double sum = 0;
  for (const Span& s : disk_) {
    const int r = row + s.dr;
    if (r < 0 || r >= rows) continue;
    const int c0 = std::max(col + s.dc0, row_lo_[r]), c1 = std::min(col + s.dc1, row_hi_[r]);
    if (c0 > c1) continue;
    const double* line = &prefix_[static_cast<size_t>(r) * (cols + 1)];
    sum += line[c1 + 1] - line[c0];
  }
  return sum;
}

void GreedySampler::check(const Heatmap& heatmap) {
  const HeatmapGeometry& g = heatmap.geometry;
  if (g.rows <= 0 || g.cols <= 0 || !(g.resolution > 0))
    throw InputError("GreedySampler: heatmap geometry is empty or has resolution <= 0");
  const int num_pixels = g.rows * g.cols;
  if (heatmap.values.size() != static_cast<size_t>(num_pixels))
    throw InputError("GreedySampler: heatmap has " + std::to_string(heatmap.values.size()) +
                     " values for " + std::to_string(num_pixels) + " pixels");
  int prev = -1;
  for (size_t i = 0; i < heatmap.support.size(); ++i) {
    const int p = heatmap.support[i];
    if (p <= prev || p >= num_pixels)
      throw InputError("GreedySampler: heatmap support[" + std::to_string(i) + "] = " +
                       std::to_string(p) + " is not ascending or outside [0, " +
                       std::to_string(num_pixels) + ")");
    prev = p;
  }
}

int GreedySampler::load_candidates(const Heatmap& heatmap) {
  const HeatmapGeometry& g = heatmap.geometry;
  const int cols = g.cols;
  // Slots follow the ascending support, so the first best slot is the lowest flat index.
  int n = 0;
  for (int p : heatmap.support) {
    const float v = heatmap.values[p];
    if (!(v > 0.f)) continue;
    slot_of_pixel_[p] = n;
    cand_pixel_[n] = p;
    work_[p] = v;
    ++n;
  }
  // First scores from row prefix sums over the candidates' column range of each row: two
  // lookups per disk row instead of a sum over its span. Mass lies only on candidates, so the
  // sums are those of disk_score(). The candidates ascend, so their rows are followed as they go
  // (no integer division per candidate: it cost more than the rest of a candidate's work).
  for (int s = 0, r = 0, row_start = 0; s < n; ++s) {
    while (cand_pixel_[s] >= row_start + cols) {
      ++r;
      row_start += cols;
    }
    const int c = cand_pixel_[s] - row_start;
    row_lo_[r] = std::min(row_lo_[r], c);
    row_hi_[r] = std::max(row_hi_[r], c);
  }
  for (int r = 0; r < g.rows; ++r) {
    if (row_hi_[r] < row_lo_[r]) continue;
    double* line = &prefix_[static_cast<size_t>(r) * (cols + 1)];
    const float* mass = &work_[static_cast<size_t>(r) * cols];
    double acc = 0;
    line[row_lo_[r]] = 0;
    for (int c = row_lo_[r]; c <= row_hi_[r]; ++c) line[c + 1] = acc += mass[c];
  }
  for (int s = 0, r = 0, row_start = 0; s < n; ++s) {
    while (cand_pixel_[s] >= row_start + cols) {
      ++r;
      row_start += cols;
    }
    score_[s] = prefix_disk_score(r, cand_pixel_[s] - row_start);
  }
  for (int r = 0; r < g.rows; ++r) {
    row_lo_[r] = cols;
    row_hi_[r] = -1;
  }
  return n;
}

void GreedySampler::take_disk(int row, int col) {
  const int rows = prepared_.rows, cols = prepared_.cols;
  for (const Span& s : disk_) {
    const int r = row + s.dr;
    if (r < 0 || r >= rows) continue;
    const int c0 = std::max(col + s.dc0, 0), c1 = std::min(col + s.dc1, cols - 1);
    std::fill(&work_[static_cast<size_t>(r) * cols + c0], &work_[static_cast<size_t>(r) * cols + c1] + 1, 0.f);
  }
  // Only candidates within 2r share a pixel with the zeroed disk; recomputing their sums
  // (rather than subtracting) keeps a fully zeroed disk at exactly 0.
  for (const Span& s : disk2_) {
    const int r = row + s.dr;
    if (r < 0 || r >= rows) continue;
    const int c0 = std::max(col + s.dc0, 0), c1 = std::min(col + s.dc1, cols - 1);
    const int* slots = &slot_of_pixel_[static_cast<size_t>(r) * cols];
    for (int cc = c0; cc <= c1; ++cc)
      if (slots[cc] >= 0) score_[slots[cc]] = disk_score(r, cc);
  }
}

int GreedySampler::sample(const Heatmap& heatmap, int k, std::vector<EndPoint>& out) {
  out.clear();
  check(heatmap);
  if (k <= 0) return 0;
  const HeatmapGeometry& g = heatmap.geometry;
  prepare(g);
  if (out.capacity() < static_cast<size_t>(k)) out.reserve(k);
  const int n = load_candidates(heatmap);

  double total = 0;
  while (static_cast<int>(out.size()) < k) {
    int best = -1;
    double best_score = 0;
    for (int s = 0; s < n; ++s)
      if (score_[s] > best_score) {
        best_score = score_[s];
        best = s;
      }
    if (best < 0) break;  // no mass left
    const int pixel = cand_pixel_[best];
    const Vec2 c = g.center(pixel);
    EndPoint e;
    e.x = c.x();
    e.y = c.y();
    e.mass = best_score;
    out.push_back(e);
    total += best_score;
    take_disk(pixel / g.cols, pixel % g.cols);
  }
  for (EndPoint& e : out) {
    e.probability = e.mass / total;
    // The disk around a pick holds mass, and a weighted mean of points in a disk always has one of
    // them within the radius: a step finds an empty disk only through rounding.
    for (int step = 0; step < mean_shift_steps_; ++step)
      if (!mean_shift(heatmap, e)) break;
  }
  for (int s = 0; s < n; ++s) {  // the dense images back to zero / -1 for the next call
    work_[cand_pixel_[s]] = 0.f;
    slot_of_pixel_[cand_pixel_[s]] = -1;
  }
  return static_cast<int>(out.size());
}

}  // namespace gohome
