#include "gohome/projection.hpp"

#include <algorithm>
#include <type_traits>

namespace gohome {

namespace {
// Calls f with the channel count as a compile-time constant for the common widths (the loops
// over channels then compile to a few vector operations), or 0 for "use the runtime count".
template <typename F>
void with_channels(int channels, F&& f) {
  switch (channels) {
    case 8: f(std::integral_constant<int, 8>{}); break;
    case 16: f(std::integral_constant<int, 16>{}); break;
    default: f(std::integral_constant<int, 0>{}); break;
  }
}
// dst[0, n) += src[0, n); the values never overlap the image's storage. A fixed count of channels
// adds as one vector instead of one float at a time.
template <int kFixed>
inline void add_channels(float* __restrict dst, const float* __restrict src, int n) {
  if constexpr (kFixed > 0) {
    // One vector of the compiler's extension: GCC's SLP pass leaves the unrolled loop scalar here.
    typedef float Row __attribute__((vector_size(kFixed * sizeof(float))));
    Row a, b;
    __builtin_memcpy(&a, dst, sizeof a);
    __builtin_memcpy(&b, src, sizeof b);
    a += b;
    __builtin_memcpy(dst, &a, sizeof a);
  } else {
    for (int c = 0; c < n; ++c) dst[c] += src[c];
  }
}
}  // namespace

void SparseImage::reset(int num_pixels, int channels) {
  if (num_pixels != num_pixels_ || channels != channels_ ||
      slot_.size() != static_cast<size_t>(num_pixels)) {
    num_pixels_ = num_pixels;
    channels_ = channels;
    slot_.assign(num_pixels, -1);
    data_.assign(static_cast<size_t>(num_pixels) * channels, 0.0f);
    count_.assign(num_pixels, 0.0f);
    bits_.assign((static_cast<size_t>(num_pixels) + 63) / 64, 0);
    zeros_.assign(channels, 0.0f);
    touched_.clear();
    touched_.reserve(num_pixels);  // every pixel at most once: no growth later
    slot_pixel_.clear();
    slot_pixel_.reserve(num_pixels);
    finalized_ = false;
    return;
  }
  for (int p : touched_) {
    slot_[p] = -1;
    if (!finalized_) bits_[p >> 6] = 0;  // finalize_mean() already cleared them
  }
  std::fill_n(data_.begin(), touched_.size() * channels_, 0.0f);
  std::fill_n(count_.begin(), touched_.size(), 0.0f);
  touched_.clear();
  slot_pixel_.clear();
  finalized_ = false;
}

float* SparseImage::at(int p) {
  if (slot_[p] >= 0) return slot_data(slot_[p]);
  std::fill(zeros_.begin(), zeros_.end(), 0.0f);
  return zeros_.data();
}

void SparseImage::scatter_add(const int32_t* pixel, const float* values, int n, int stride,
                              int32_t* cell_slot) {
  with_channels(channels_, [&](auto fixed) {
    const int channels = fixed() ? fixed() : channels_;
    for (int i = 0; i < n; ++i) {
      const int p = pixel[i];
      if (p < 0 || p >= num_pixels_) {
        if (cell_slot) cell_slot[i] = -1;
        continue;
      }
      int s = slot_[p];
      if (s < 0) {
        s = slot_[p] = static_cast<int>(touched_.size());
        touched_.push_back(p);
        slot_pixel_.push_back(p);
        bits_[p >> 6] |= uint64_t{1} << (p & 63);
      }
      if (cell_slot) cell_slot[i] = s;
      count_[s] += 1.0f;
      add_channels<fixed()>(slot_data(s), values + static_cast<size_t>(i) * stride, channels);
    }
  });
}

void SparseImage::finalize_mean() {
  const size_t used = touched_.size();
  with_channels(channels_, [&](auto fixed) {
    const int channels = fixed() ? fixed() : channels_;
    for (size_t s = 0; s < used; ++s) {
      const float inv = 1.0f / count_[s];
      float* v = slot_data(static_cast<int>(s));
      for (int c = 0; c < channels; ++c) v[c] *= inv;
    }
  });
  // Ascending order from the bitmap (a bucket sort with one bit per pixel), clearing it on the way.
  size_t out = 0;
  for (size_t w = 0; w < bits_.size() && out < used; ++w) {
    uint64_t word = bits_[w];
    bits_[w] = 0;
    while (word) {
      touched_[out++] = static_cast<int>(w * 64 + __builtin_ctzll(word));
      word &= word - 1;
    }
  }
  finalized_ = true;
}

void SparseImage::gather(const int32_t* pixel, int n, float* out, int stride) const {
  with_channels(channels_, [&](auto fixed) {
    const int channels = fixed() ? fixed() : channels_;
    for (int i = 0; i < n; ++i) {
      const int p = pixel[i];
      float* dst = out + static_cast<size_t>(i) * stride;
      const int s = p < 0 || p >= num_pixels_ ? -1 : slot_[p];
      const float* src = s < 0 ? zeros_.data() : slot_data(s);
      for (int c = 0; c < channels; ++c) dst[c] = src[c];
    }
  });
}

}  // namespace gohome
