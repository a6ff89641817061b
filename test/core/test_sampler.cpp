// GreedySampler against hand-built heatmaps and a brute-force full-image reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "gohome/errors.hpp"
#include "gohome/heatmap.hpp"
#include "gohome/sampler.hpp"

// Counts heap allocations of this test binary (the sampler must not allocate once warmed up).
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

using gohome::EndPoint;
using gohome::GreedySampler;
using gohome::Heatmap;
using gohome::HeatmapGeometry;

HeatmapGeometry make_geometry(int rows, int cols, double res) {
  HeatmapGeometry g;
  g.rows = rows;
  g.cols = cols;
  g.resolution = res;
  g.origin_x = -3.0;
  g.origin_y = 2.0;
  return g;
}

// Sets pixel (row, col) and keeps the support ascending.
struct Builder {
  Heatmap h;
  explicit Builder(const HeatmapGeometry& g) { h.reset(g); }
  Builder& set(int row, int col, float v) {
    const int p = row * h.geometry.cols + col;
    h.values[p] = v;
    h.support.insert(std::lower_bound(h.support.begin(), h.support.end(), p), p);
    return *this;
  }
};

// Centre of pixel (row, col), written from the spec (not from HeatmapGeometry::center).
double cx(const HeatmapGeometry& g, int col) { return g.origin_x + (col + 0.5) * g.resolution; }
double cy(const HeatmapGeometry& g, int row) { return g.origin_y + (row + 0.5) * g.resolution; }

TEST(GreedySampler, OnePeakTakesAllMassAtItsCentre) {
  const auto g = make_geometry(30, 40, 0.5);
  Builder b(g);
  for (int dr = -1; dr <= 1; ++dr)
    for (int dc = -1; dc <= 1; ++dc) b.set(10 + dr, 12 + dc, (dr == 0 && dc == 0) ? 0.5f : 0.05f);
  GreedySampler sampler(1.0);  // 2 px: the 3x3 blob (corner at sqrt(2) px) is inside
  std::vector<EndPoint> out;
  ASSERT_EQ(sampler.sample(b.h, 6, out), 1);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_DOUBLE_EQ(out[0].x, cx(g, 12));
  EXPECT_DOUBLE_EQ(out[0].y, cy(g, 10));
  EXPECT_NEAR(out[0].mass, 0.9, 1e-6);
  EXPECT_DOUBLE_EQ(out[0].probability, 1.0);
}

TEST(GreedySampler, CloseModesAreCountedOnceAndTheNextPickIsElsewhere) {
  const auto g = make_geometry(50, 50, 0.5);
  Builder b(g);
  b.set(20, 20, 1.0f).set(20, 22, 0.8f)  // 1 m apart, within r = 1.5 m
      .set(40, 40, 0.3f);                // far away
  GreedySampler sampler(1.5);
  std::vector<EndPoint> out;
  ASSERT_EQ(sampler.sample(b.h, 6, out), 2);
  // Both close pixels score 1.8; the tie goes to the lower flat index (20, 20).
  EXPECT_DOUBLE_EQ(out[0].x, cx(g, 20));
  EXPECT_DOUBLE_EQ(out[0].y, cy(g, 20));
  EXPECT_NEAR(out[0].mass, 1.8, 1e-6);
  EXPECT_DOUBLE_EQ(out[1].x, cx(g, 40));
  EXPECT_DOUBLE_EQ(out[1].y, cy(g, 40));
  EXPECT_NEAR(out[1].mass, 0.3, 1e-6);
  EXPECT_NEAR(out[0].probability, 1.8 / 2.1, 1e-6);
  EXPECT_NEAR(out[1].probability, 0.3 / 2.1, 1e-6);
}

TEST(GreedySampler, FarModesAreBothFoundWithProportionalProbabilities) {
  const auto g = make_geometry(60, 60, 0.5);
  Builder b(g);
  // Mode A: mass 0.6 centred at (10, 10); mode B: mass 0.3 centred at (45, 50).
  // The side pixels are 3 px (1.5 m) from the centre and 6 px (more than r) from each other, so
  // only the centre's disk (r = 3.6 px) holds a whole mode.
  b.set(10, 10, 0.4f).set(10, 13, 0.1f).set(13, 10, 0.1f);
  b.set(45, 50, 0.2f).set(45, 47, 0.05f).set(45, 53, 0.05f);
  GreedySampler sampler(1.8);
  std::vector<EndPoint> out;
  // k larger than the number of modes: the sampler stops when the mass is gone.
  ASSERT_EQ(sampler.sample(b.h, 6, out), 2);
  EXPECT_DOUBLE_EQ(out[0].x, cx(g, 10));
  EXPECT_DOUBLE_EQ(out[0].y, cy(g, 10));
  EXPECT_DOUBLE_EQ(out[1].x, cx(g, 50));
  EXPECT_DOUBLE_EQ(out[1].y, cy(g, 45));
  EXPECT_NEAR(out[0].probability, 2.0 / 3.0, 1e-6);
  EXPECT_NEAR(out[1].probability, 1.0 / 3.0, 1e-6);
  EXPECT_GE(out[0].mass, out[1].mass);
}

TEST(GreedySampler, MeanShiftMovesToTheDiskMeanAndKeepsTheMasses) {
  const auto g = make_geometry(50, 50, 0.5);
  Builder b(g);
  b.set(20, 20, 1.0f).set(20, 22, 0.8f)  // one disk (r = 1.5 m) holds both
      .set(20, 21, -0.5f)                // no mass: ignored by the steps too
      .set(40, 40, 0.3f);
  for (int steps : {1, 3}) {
    SCOPED_TRACE(steps);
    GreedySampler sampler(1.5, steps);
    std::vector<EndPoint> out;
    ASSERT_EQ(sampler.sample(b.h, 6, out), 2);
    // Picked at (20, 20) as without steps; it moves 0.8 / 1.8 of the 1 m between the two pixels.
    // Both stay inside the moved disk, so further steps stay there.
    EXPECT_NEAR(out[0].x, cx(g, 20) + 1.0 * 0.8 / 1.8, 1e-6);
    EXPECT_NEAR(out[0].y, cy(g, 20), 1e-12);
    EXPECT_NEAR(out[0].mass, 1.8, 1e-6);
    EXPECT_NEAR(out[1].x, cx(g, 40), 1e-12);  // a lone pixel is its own mean
    EXPECT_NEAR(out[1].y, cy(g, 40), 1e-12);
    EXPECT_NEAR(out[0].probability, 1.8 / 2.1, 1e-6);
  }
}

TEST(GreedySampler, MeanShiftUsesTheWholeHeatmapStepByStep) {
  const auto g = make_geometry(10, 30, 0.5);
  Builder b(g);
  // Row 5, 1 m apart; r = 1 m (2 px). Scores: col 10: 1.6, col 12: 2.1, col 14: 1.5, col 16: 0.9.
  // Picks: col 12 (takes cols 10..14), then col 14 (0.4, tied with col 16 and the lower index).
  b.set(5, 10, 1.0f).set(5, 12, 0.6f).set(5, 14, 0.5f).set(5, 16, 0.4f);
  auto cols_of = [&](int steps) {
    std::vector<EndPoint> out;
    GreedySampler(1.0, steps).sample(b.h, 6, out);
    std::vector<double> cols;
    for (const auto& e : out) {
      EXPECT_NEAR(e.y, cy(g, 5), 1e-12);
      cols.push_back((e.x - cx(g, 0)) / 0.5);  // fractional column
    }
    return cols;
  };
  const auto c0 = cols_of(0), c1 = cols_of(1), c2 = cols_of(2);
  ASSERT_EQ(c0.size(), 2u);
  ASSERT_EQ(c1.size(), 2u);
  ASSERT_EQ(c2.size(), 2u);
  EXPECT_NEAR(c0[0], 12, 1e-9);
  EXPECT_NEAR(c0[1], 14, 1e-9);
  // Step 1: cols 10..14 -> (10*1.0 + 12*0.6 + 14*0.5) / 2.1; cols 12..16 -> (7.2 + 7 + 6.4) / 1.5.
  // The second mean counts the mass the first pick took: the whole heatmap, not what is left.
  EXPECT_NEAR(c1[0], 24.2 / 2.1, 1e-6);
  EXPECT_NEAR(c1[1], 20.6 / 1.5, 1e-6);
  // Step 2: from 11.52 the disk holds cols 10 and 12; from 13.73 it holds cols 12 and 14.
  EXPECT_NEAR(c2[0], 17.2 / 1.6, 1e-6);
  EXPECT_NEAR(c2[1], 14.2 / 1.1, 1e-6);
}

TEST(GreedySampler, RejectsNegativeMeanShiftSteps) {
  EXPECT_THROW(GreedySampler(1.0, -1), gohome::InputError);
}

TEST(GreedySampler, KLimitsThePicks) {
  const auto g = make_geometry(60, 60, 0.5);
  Builder b(g);
  b.set(5, 5, 0.5f).set(30, 30, 0.3f).set(55, 55, 0.2f);
  GreedySampler sampler(1.0);
  std::vector<EndPoint> out;
  ASSERT_EQ(sampler.sample(b.h, 2, out), 2);
  EXPECT_DOUBLE_EQ(out[1].x, cx(g, 30));
  EXPECT_NEAR(out[0].probability, 0.5 / 0.8, 1e-6);  // normalised over the picks made
}

TEST(GreedySampler, EmptyHeatmapGivesNoPoint) {
  const auto g = make_geometry(20, 20, 0.5);
  Heatmap h;
  h.reset(g);
  GreedySampler sampler(1.8);
  std::vector<EndPoint> out(3);
  EXPECT_EQ(sampler.sample(h, 6, out), 0);
  EXPECT_TRUE(out.empty());
  // Support pixels that hold no mass are no candidates either.
  h.support = {3, 17, 250};
  EXPECT_EQ(sampler.sample(h, 6, out), 0);
  EXPECT_TRUE(out.empty());
}

TEST(GreedySampler, DiskBoundaryIsInclusiveAtExactlyR) {
  const auto g = make_geometry(40, 40, 0.5);
  Builder b(g);
  b.set(10, 10, 1.0f).set(10, 12, 0.25f);  // 1.0 m apart
  std::vector<EndPoint> out;
  GreedySampler at_r(1.0);
  ASSERT_EQ(at_r.sample(b.h, 6, out), 1);
  EXPECT_NEAR(out[0].mass, 1.25, 1e-6);
  GreedySampler below(1.0 - 1e-6);  // the pixel is at r + 1e-6: outside
  ASSERT_EQ(below.sample(b.h, 6, out), 2);
  EXPECT_NEAR(out[0].mass, 1.0, 1e-6);
  EXPECT_NEAR(out[1].mass, 0.25, 1e-6);

  // Diagonal: offset (3, 4) px = 2.5 m.
  Builder d(g);
  d.set(10, 10, 1.0f).set(13, 14, 0.5f);
  GreedySampler diag(2.5);
  ASSERT_EQ(diag.sample(d.h, 6, out), 1);
  EXPECT_NEAR(out[0].mass, 1.5, 1e-6);
  GreedySampler diag_below(2.5 - 1e-6);
  EXPECT_EQ(diag_below.sample(d.h, 6, out), 2);
}

TEST(GreedySampler, BoundaryHoldsWhenTheRadiusRatioRoundsDown) {
  // 0.3 / 0.1 is 2.9999999999999996 in doubles; a centre 3 px away is still at exactly r.
  const auto g = make_geometry(30, 30, 0.1);
  Builder b(g);
  b.set(10, 10, 1.0f).set(10, 13, 0.5f);
  GreedySampler sampler(0.3);
  std::vector<EndPoint> out;
  ASSERT_EQ(sampler.sample(b.h, 6, out), 1);
  EXPECT_NEAR(out[0].mass, 1.5, 1e-6);
}

TEST(GreedySampler, RejectsUnsortedSupport) {
  const auto g = make_geometry(10, 10, 0.5);
  Heatmap h;
  h.reset(g);
  h.values[5] = h.values[3] = 1.f;
  h.support = {5, 3};
  GreedySampler sampler(1.0);
  std::vector<EndPoint> out;
  EXPECT_THROW(sampler.sample(h, 2, out), gohome::InputError);
  h.support = {3, 100};
  EXPECT_THROW(sampler.sample(h, 2, out), gohome::InputError);
}

// Brute force on the full image, in lockstep with the sampler's picks: candidates are the
// initially non-zero pixels; at every step each candidate's score is recomputed over every pixel
// of the image, the sampler's pick must be a candidate whose score is the best one (within
// rounding: disks that cover the same pixels tie, and the sampler's incrementally updated sums
// may order them either way), and its disk is then cleared. Returns the number of picks that
// were ties, and fails the test on any other difference.
int check_greedy_picks(const Heatmap& h, double r, int k, const std::vector<EndPoint>& out,
                       const std::string& label) {
  const auto& g = h.geometry;
  std::vector<double> img(h.values.begin(), h.values.end());
  std::vector<int> cands;
  for (int p = 0; p < g.rows * g.cols; ++p)
    if (img[p] > 0) cands.push_back(p);
  auto inside = [&](int p, int q) {
    const double dx = (p % g.cols - q % g.cols) * g.resolution;
    const double dy = (p / g.cols - q / g.cols) * g.resolution;
    return dx * dx + dy * dy <= r * r + 1e-9;
  };
  auto score = [&](int c) {
    double s = 0;
    for (int q = 0; q < g.rows * g.cols; ++q)
      if (inside(c, q)) s += img[q];
    return s;
  };
  int ties = 0, picks = 0;
  double total = 0;
  for (int step = 0; step < k; ++step) {
    double best = 0;
    int best_cand = -1;
    for (int c : cands) {
      const double s = score(c);
      if (s > best) best = s, best_cand = c;
    }
    if (best_cand < 0) break;  // no mass left: the sampler must stop here too
    EXPECT_LT(step, static_cast<int>(out.size())) << label << ": stopped at pick " << step;
    if (step >= static_cast<int>(out.size())) return ties;
    const int pick = g.index(out[step].x, out[step].y);
    EXPECT_TRUE(std::find(cands.begin(), cands.end(), pick) != cands.end()) << label << " pick " << step;
    EXPECT_DOUBLE_EQ(out[step].x, g.center(pick).x()) << label << " pick " << step;  // a pixel centre
    EXPECT_DOUBLE_EQ(out[step].y, g.center(pick).y()) << label << " pick " << step;
    const double tol = 1e-5 * (1 + best);
    const double got = score(pick);
    EXPECT_NEAR(got, best, tol) << label << " pick " << step << ": not the best disk";
    EXPECT_NEAR(out[step].mass, got, 1e-6 * (1 + got)) << label << " pick " << step;
    if (pick != best_cand) ++ties;
    for (int q = 0; q < g.rows * g.cols; ++q)
      if (inside(pick, q)) img[q] = 0;
    total += out[step].mass;
    ++picks;
  }
  EXPECT_EQ(picks, static_cast<int>(out.size())) << label << ": picks past the mass";
  for (int i = 0; i < picks; ++i) EXPECT_NEAR(out[i].probability, out[i].mass / total, 1e-6) << label;
  return ties;
}

// `steps` mean-shift steps from each of the given points: the mean of the centres of the
// positive pixels within r, weighted by the heatmap (from the spec: every pixel is tested).
std::vector<EndPoint> mean_shift(const Heatmap& h, double r, int steps, std::vector<EndPoint> ends) {
  const auto& g = h.geometry;
  const double limit = (r / g.resolution) * (r / g.resolution) + 1e-9;
  for (auto& e : ends)
    for (int step = 0; step < steps; ++step) {
      double w = 0, wx = 0, wy = 0;
      for (int q = 0; q < g.rows * g.cols; ++q) {
        const double x = cx(g, q % g.cols), y = cy(g, q / g.cols), v = h.values[q];
        const double dx = (x - e.x) / g.resolution, dy = (y - e.y) / g.resolution;
        if (v > 0 && dx * dx + dy * dy <= limit) w += v, wx += v * x, wy += v * y;
      }
      if (w <= 0) break;
      e.x = wx / w;
      e.y = wy / w;
    }
  return ends;
}

TEST(GreedySampler, MatchesBruteForceOnRandomSparseHeatmaps) {
  std::mt19937 rng(1234);
  const auto g = make_geometry(48, 56, 0.5);
  GreedySampler sampler(1.8);  // one sampler for every case: buffers must be restored
  GreedySampler sampler_r1(1.0);
  GreedySampler shift(1.8, 1), shift_r1(1.0, 3);
  std::vector<EndPoint> out, shifted;
  int ties = 0, picks = 0;
  for (int trial = 0; trial < 30; ++trial) {
    Heatmap h;
    h.reset(g);
    std::uniform_int_distribution<int> row(0, g.rows - 1), col(0, g.cols - 1), blob(-4, 4);
    std::uniform_real_distribution<float> val(0.01f, 1.0f);
    std::vector<int> pix;
    const int clusters = 1 + trial % 7;
    for (int c = 0; c < clusters; ++c) {
      const int r0 = row(rng), c0 = col(rng);
      for (int i = 0; i < 25; ++i) {
        const int rr = r0 + blob(rng), cc = c0 + blob(rng);
        if (rr < 0 || rr >= g.rows || cc < 0 || cc >= g.cols) continue;
        pix.push_back(rr * g.cols + cc);
      }
    }
    // Scattered singles, and some support pixels that hold zero.
    for (int i = 0; i < 10; ++i) pix.push_back(row(rng) * g.cols + col(rng));
    std::sort(pix.begin(), pix.end());
    pix.erase(std::unique(pix.begin(), pix.end()), pix.end());
    for (size_t i = 0; i < pix.size(); ++i) h.values[pix[i]] = (i % 9 == 4) ? 0.f : val(rng);
    h.support = pix;

    const int k = 1 + trial % 8;
    for (auto [plain, with_shift] : {std::pair{&sampler, &shift}, std::pair{&sampler_r1, &shift_r1}}) {
      const std::string label = "trial " + std::to_string(trial) + " r " + std::to_string(plain->radius());
      const int n = plain->sample(h, k, out);
      ASSERT_EQ(n, static_cast<int>(out.size()));
      ties += check_greedy_picks(h, plain->radius(), k, out, label);
      picks += n;
      // The mean-shift sampler makes the same picks, then moves them (sums in another order).
      const int m = with_shift->sample(h, k, shifted);
      ASSERT_EQ(m, n) << label;
      const auto ref = mean_shift(h, plain->radius(), with_shift->mean_shift_steps(), out);
      for (int i = 0; i < m; ++i) {
        EXPECT_NEAR(shifted[i].x, ref[i].x, 1e-9) << label << " pick " << i;
        EXPECT_NEAR(shifted[i].y, ref[i].y, 1e-9) << label << " pick " << i;
        EXPECT_EQ(shifted[i].mass, out[i].mass) << label << " pick " << i;
        EXPECT_EQ(shifted[i].probability, out[i].probability) << label << " pick " << i;
      }
    }
  }
  std::printf("%d picks checked, %d of them between tied disks\n", picks, ties);
  EXPECT_GT(picks, 100);
}

TEST(GreedySampler, RepeatedCallsAreIndependent) {
  const auto g = make_geometry(30, 30, 0.5);
  Builder a(g), b(g);
  a.set(3, 3, 1.0f).set(20, 20, 0.5f);
  b.set(10, 25, 0.7f);
  GreedySampler sampler(1.8);
  std::vector<EndPoint> first, again, other;
  sampler.sample(a.h, 6, first);
  sampler.sample(b.h, 6, other);
  sampler.sample(a.h, 6, again);
  ASSERT_EQ(first.size(), 2u);
  ASSERT_EQ(other.size(), 1u);
  ASSERT_EQ(again.size(), first.size());
  for (size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].x, again[i].x);
    EXPECT_EQ(first[i].mass, again[i].mass);
  }
}

TEST(GreedySampler, DoesNotAllocateAfterTheFirstCallOfAGeometry) {
  const auto g = make_geometry(384, 384, 0.5);
  Builder a(g), b(g);
  for (int i = 0; i < 40; ++i) a.set(100 + i, 50 + 2 * i, 0.1f + 0.01f * i);
  for (int i = 0; i < 400; ++i) b.set(10 + i % 300, 300 - i % 250, 0.5f);  // larger support
  GreedySampler sampler(1.8);
  std::vector<EndPoint> out;
  sampler.sample(a.h, 6, out);
  const long probe_before = g_allocations.load();
  { std::vector<int> probe(4); probe[0] = 1; }
  ASSERT_GT(g_allocations.load(), probe_before) << "the allocation counter sees nothing";
  GreedySampler fresh(1.8);  // a new sampler allocates on its first call, and only there
  std::vector<EndPoint> fresh_out;
  const long fresh_before = g_allocations.load();
  fresh.sample(a.h, 6, fresh_out);
  EXPECT_GT(g_allocations.load(), fresh_before);
  const long before = g_allocations.load();
  const int n = sampler.sample(b.h, 6, out);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(n, 6);
  GreedySampler shift(1.8, 3);
  shift.sample(a.h, 6, out);
  const long shift_before = g_allocations.load();
  EXPECT_EQ(shift.sample(b.h, 6, out), 6);
  EXPECT_EQ(g_allocations.load() - shift_before, 0);
}

}  // namespace
