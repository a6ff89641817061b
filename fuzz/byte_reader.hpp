#pragma once
// Turns fuzzer bytes into the values a harness needs. Numbers come mostly from a palette of
// edge cases (0, NaN, infinities, huge, tiny, negative), sometimes raw, so that short inputs
// reach deep code and raw bit patterns are still tried.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace gohome::fuzz {

class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : p_(data), end_(data + size) {}
  bool empty() const { return p_ >= end_; }
  uint8_t byte() { return empty() ? 0 : *p_++; }
  int small(int n) { return n <= 0 ? 0 : byte() % n; }  // [0, n)
  bool flag() { return byte() & 1; }
  double raw_double() {
    double v = 0;
    if (end_ - p_ >= 8) {
      std::memcpy(&v, p_, 8);
      p_ += 8;
    } else {
      p_ = end_;
    }
    return v;
  }
  // Around `scale` usually; an edge case or raw bits sometimes.
  double number(double scale) {
    const uint8_t k = byte();
    if (k < 200) return scale * (static_cast<double>(static_cast<int8_t>(byte())) / 64.0);
    switch (k % 12) {
      case 0: return 0.0;
      case 1: return std::numeric_limits<double>::quiet_NaN();
      case 2: return std::numeric_limits<double>::infinity();
      case 3: return -std::numeric_limits<double>::infinity();
      case 4: return 1e30;
      case 5: return -1e7;
      case 6: return 1e7 + 1;
      case 7: return std::numeric_limits<double>::denorm_min();
      case 8: return std::numeric_limits<double>::max();
      case 9: return -0.0;
      default: return raw_double();
    }
  }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
};

}  // namespace gohome::fuzz
