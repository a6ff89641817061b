// Small scene builders shared by the core tests.
#pragma once

#include <cstdint>

#include "gohome/scene.hpp"

namespace gohome_test {

// A straight lanelet from a to b of constant width.
inline gohome::Lanelet straight(int64_t id, gohome::Vec2 a, gohome::Vec2 b, double width) {
  gohome::Lanelet l;
  l.id = id;
  l.centerline = {a, b};
  l.width = width;
  return l;
}

}  // namespace gohome_test
