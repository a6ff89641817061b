#pragma once
// The MissRate-optimising greedy sampler of HOME/GOHOME (docs/architecture.md, "Sampler").
#include <vector>

#include "gohome/heatmap.hpp"

namespace gohome {

struct EndPoint {
  double x = 0, y = 0;    // target frame: the picked pixel's centre, moved by the mean-shift steps
  double mass = 0;        // heatmap mass captured by the disk when picked
  double probability = 0; // mass / sum of the picked masses
};

// Candidates are the support pixels with a value > 0 at the start of the call (negative and NaN
// values count as no mass). A candidate stays eligible after its own pixel was zeroed, since its
// disk may still cover mass. The disk holds the pixels whose centres lie within `radius` of the
// candidate's centre, inclusive: squared pixel distances are compared to (radius/resolution)^2
// plus 1e-9, so that rounding of the ratio never drops a centre at exactly `radius`.
// Picks are made in greedy order, so their masses never increase. When the mass runs out before
// k picks (for example k larger than the number of separated modes) the call returns fewer points;
// the caller decides how to fill the rest (the Predictor pads with physics modes at probability 0).
// After the picks, `mean_shift_steps` flat-kernel mean-shift steps move each end point: to the
// heatmap-weighted mean of the centres of the pixels within `radius` of it (the whole heatmap, not
// the mass left after earlier picks; the same inclusive disk test). A disk centre is the best place
// to count mass from, not the best point to report: the steps move it towards the mass's mode.
// Masses and probabilities stay those of the picks.
class GreedySampler {
 public:
  explicit GreedySampler(double radius, int mean_shift_steps = 0);
  // Works on heatmap.support only. Returns at most k end points (fewer when the mass runs out).
  // Reuses internal buffers between calls: no allocation after the first call for a geometry
  // (and an `out` whose capacity holds k). Throws InputError on a support that is not ascending
  // or out of range.
  int sample(const Heatmap& heatmap, int k, std::vector<EndPoint>& out);
  double radius() const { return radius_; }
  int mean_shift_steps() const { return mean_shift_steps_; }

 private:
  // A disk as one contiguous column range per row offset.
  struct Span {
    int dr, dc0, dc1;
  };
  // Throws InputError for a heatmap whose geometry, values or support do not fit together.
  static void check(const Heatmap& heatmap);
  void prepare(const HeatmapGeometry& g);
  // The support's positive pixels become candidate slots with their first disk scores; returns
  // how many.
  int load_candidates(const Heatmap& heatmap);
  // A pick at (row, col): its disk's mass is removed, and the candidates it touched are rescored.
  void take_disk(int row, int col);
  double disk_score(int row, int col) const;
  // One mean-shift step of `e` on the heatmap's positive values; false when its disk is empty.
  bool mean_shift(const Heatmap& heatmap, EndPoint& e) const;
  // The same sum from the row prefix sums of the first scoring pass.
  double prefix_disk_score(int row, int col) const;

  double radius_;
  int mean_shift_steps_;
  // Dense rows*cols images, zero / -1 outside the current candidates and restored after each
  // call: the remaining mass per pixel, and the candidate slot of a pixel (O(1) lookups).
  std::vector<float> work_;
  std::vector<int> slot_of_pixel_;
  // Per candidate slot (support order): current disk score, pixel index.
  std::vector<double> score_;
  std::vector<int> cand_pixel_;
  std::vector<Span> disk_;   // radius r: the pixels a candidate's score sums
  std::vector<Span> disk2_;  // radius 2r: the candidates whose score a pick can change
  // First scoring pass: per row, the column range [row_lo_, row_hi_] of its candidates (empty
  // when hi < lo) and the prefix sums (double) of the mass over it, row r at r*(cols+1), entry
  // c+1 holding the sum of columns lo..c; restored after each call.
  std::vector<int> row_lo_, row_hi_;
  std::vector<double> prefix_;
  HeatmapGeometry prepared_;  // geometry the buffers were built for
};

}  // namespace gohome
