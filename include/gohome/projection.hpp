#pragma once
// Projection of raster cells onto the cartesian heatmap grid, overlaps averaged, and the gather
// back onto cells (docs/architecture.md, Forward steps 11 and 13). Only touched pixels are
// stored and cleared, so the cost follows the number of cells, not the image size.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gohome {

class SparseImage {
 public:
  // Sizes the buffers once (num_pixels x channels) and clears the previous content.
  void reset(int num_pixels, int channels);
  // For each cell i with pixel[i] >= 0: accumulates values[i*stride .. +channels) and a count.
  // Cells with pixel -1 (or any index outside [0, num_pixels)) are dropped. May be called several
  // times before finalize_mean().
  // With cell_slot, also cell_slot[i] = the slot of cell i's pixel (-1 for a dropped cell), so that
  // later passes over the cells read their pixel's row without looking the pixel up again.
  void scatter_add(const int32_t* pixel, const float* values, int n, int stride,
                   int32_t* cell_slot = nullptr);
  // Divides every touched pixel by its count and sorts touched() ascending. Once per reset().
  void finalize_mean();
  // For each cell: copies its pixel's channels to out[i*stride ..]; zeros for pixel -1.
  void gather(const int32_t* pixel, int n, float* out, int stride) const;

  int channels() const { return channels_; }
  int num_pixels() const { return num_pixels_; }
  // Touched pixels: ascending after finalize_mean(), in first-touch order before.
  const std::vector<int>& touched() const { return touched_; }
  float count(int p) const { return slot_[p] < 0 ? 0.0f : count_[slot_[p]]; }
  // A pixel's channels; an untouched pixel reads zeros (and writes to it are not kept).
  const float* at(int p) const { return slot_[p] < 0 ? zeros_.data() : slot_data(slot_[p]); }
  float* at(int p);

  // Touched pixels are stored compactly, one slot each in first-touch order; slot(p) is -1 for
  // an untouched pixel. Slot-order loops read and write the channels contiguously.
  int num_slots() const { return static_cast<int>(touched_.size()); }
  int slot(int p) const { return slot_[p]; }
  const float* slot_data(int s) const { return &data_[static_cast<size_t>(s) * channels_]; }
  float* slot_data(int s) { return &data_[static_cast<size_t>(s) * channels_]; }
  float slot_count(int s) const { return count_[s]; }
  int slot_pixel(int s) const { return slot_pixel_[s]; }  // the pixel of slot s

 private:
  int num_pixels_ = 0, channels_ = 0;
  bool finalized_ = false;
  std::vector<int> slot_;        // (num_pixels) slot of a pixel, -1 untouched
  std::vector<float> data_;      // (num_pixels * channels) by slot; only num_slots() used
  std::vector<float> count_;     // (num_pixels) by slot
  std::vector<uint64_t> bits_;   // one bit per pixel, set while touched and not finalized
  std::vector<float> zeros_;     // (channels) what an untouched pixel reads
  std::vector<int> touched_;
  std::vector<int> slot_pixel_;  // (num_slots) first-touch order, kept when touched_ is sorted
};

}  // namespace gohome
