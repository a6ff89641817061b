#include "gohome/sim/geo.hpp"

#include <array>
#include <cmath>

#include "gohome/scene.hpp"  // kPi

namespace gohome::geo {
namespace {

constexpr double kDeg = kPi / 180.0;
// WGS84
constexpr double kA = 6378137.0;
constexpr double kF = 1.0 / 298.257223563;
constexpr double kUtmK0 = 0.9996;
constexpr double kUtmFalseEasting = 500000.0;
constexpr double kUtmFalseNorthingSouth = 10000000.0;

// Series coefficients in the third flattening n (Karney 2011, eqs. 35 and 36), to n^6.
struct Krueger {
  double n, e, A;  // third flattening, eccentricity, rectifying radius
  std::array<double, 6> alpha, beta;
  Krueger() {
    n = kF / (2 - kF);
    e = std::sqrt(kF * (2 - kF));
    const double n2 = n * n, n3 = n2 * n, n4 = n3 * n, n5 = n4 * n, n6 = n5 * n;
    A = kA / (1 + n) * (1 + n2 / 4 + n4 / 64 + n6 / 256);
    alpha = {n / 2 - 2 * n2 / 3 + 5 * n3 / 16 + 41 * n4 / 180 - 127 * n5 / 288 + 7891 * n6 / 37800,
             13 * n2 / 48 - 3 * n3 / 5 + 557 * n4 / 1440 + 281 * n5 / 630 - 1983433 * n6 / 1935360,
             61 * n3 / 240 - 103 * n4 / 140 + 15061 * n5 / 26880 + 167603 * n6 / 181440,
             49561 * n4 / 161280 - 179 * n5 / 168 + 6601661 * n6 / 7257600,
             34729 * n5 / 80640 - 3418889 * n6 / 1995840,
             212378941 * n6 / 319334400};
    beta = {n / 2 - 2 * n2 / 3 + 37 * n3 / 96 - n4 / 360 - 81 * n5 / 512 + 96199 * n6 / 604800,
            n2 / 48 + n3 / 15 - 437 * n4 / 1440 + 46 * n5 / 105 - 1118711 * n6 / 3870720,
            17 * n3 / 480 - 37 * n4 / 840 - 209 * n5 / 4480 + 5569 * n6 / 90720,
            4397 * n4 / 161280 - 11 * n5 / 504 - 830251 * n6 / 7257600,
            4583 * n5 / 161280 - 108847 * n6 / 3991680,
            20648693 * n6 / 638668800};
  }
};

const Krueger& krueger() {
  static const Krueger k;
  return k;
}

}  // namespace

Eigen::Vector2d tm_forward(const LatLon& p, double lon0_deg, double k0) {
  const Krueger& K = krueger();
  const double phi = p.lat * kDeg;
  const double lam = (p.lon - lon0_deg) * kDeg;
  const double s = std::sin(phi);
  // Conformal latitude as t = tan(chi).
  const double t = std::sinh(std::atanh(s) - K.e * std::atanh(K.e * s));
  const double xi_p = std::atan2(t, std::cos(lam));
  const double eta_p = std::atanh(std::sin(lam) / std::sqrt(1 + t * t));
  double xi = xi_p, eta = eta_p;
  for (int j = 1; j <= 6; ++j) {
    xi += K.alpha[j - 1] * std::sin(2 * j * xi_p) * std::cosh(2 * j * eta_p);
    eta += K.alpha[j - 1] * std::cos(2 * j * xi_p) * std::sinh(2 * j * eta_p);
  }
  return {k0 * K.A * eta, k0 * K.A * xi};
}

LatLon tm_inverse(const Eigen::Vector2d& en, double lon0_deg, double k0) {
  const Krueger& K = krueger();
  const double xi = en.y() / (k0 * K.A);
  const double eta = en.x() / (k0 * K.A);
  double xi_p = xi, eta_p = eta;
  for (int j = 1; j <= 6; ++j) {
    xi_p -= K.beta[j - 1] * std::sin(2 * j * xi) * std::cosh(2 * j * eta);
    eta_p -= K.beta[j - 1] * std::cos(2 * j * xi) * std::sinh(2 * j * eta);
  }
  const double chi = std::asin(std::sin(xi_p) / std::cosh(eta_p));
  const double lam = std::atan2(std::sinh(eta_p), std::cos(xi_p));
  // Geodetic from conformal latitude by fixed-point iteration (contracts by about e^2 per step).
  double phi = chi;
  const double q = std::tan(kPi / 4 + chi / 2);
  for (int it = 0; it < 20; ++it) {
    const double es = K.e * std::sin(phi);
    const double next = 2 * std::atan(q * std::pow((1 + es) / (1 - es), K.e / 2)) - kPi / 2;
    const bool done = std::abs(next - phi) < 1e-15;
    phi = next;
    if (done) break;
  }
  return {phi / kDeg, lon0_deg + lam / kDeg};
}

int utm_zone(double lon_deg) {
  double l = std::fmod(lon_deg + 180.0, 360.0);
  if (l < 0) l += 360.0;
  const int z = static_cast<int>(std::floor(l / 6.0)) + 1;
  return z > 60 ? 60 : z;
}

static double central_meridian(int zone) { return -183.0 + 6.0 * zone; }

Eigen::Vector2d utm_forward(const LatLon& p, int zone, bool north) {
  Eigen::Vector2d en = tm_forward(p, central_meridian(zone), kUtmK0);
  en.x() += kUtmFalseEasting;
  if (!north) en.y() += kUtmFalseNorthingSouth;
  return en;
}

LatLon utm_inverse(const Eigen::Vector2d& en, int zone, bool north) {
  Eigen::Vector2d raw(en.x() - kUtmFalseEasting, north ? en.y() : en.y() - kUtmFalseNorthingSouth);
  return tm_inverse(raw, central_meridian(zone), kUtmK0);
}

UtmLocalProjector::UtmLocalProjector(const LatLon& origin)
    : zone_(utm_zone(origin.lon)), north_(origin.lat >= 0) {
  offset_ = utm_forward(origin, zone_, north_);
}

Eigen::Vector2d UtmLocalProjector::forward(const LatLon& p) const {
  return utm_forward(p, zone_, north_) - offset_;
}

LatLon UtmLocalProjector::inverse(const Eigen::Vector2d& xy) const {
  return utm_inverse(xy + offset_, zone_, north_);
}

}  // namespace gohome::geo
