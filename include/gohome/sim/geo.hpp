#pragma once
// Transverse Mercator on the WGS84 ellipsoid (Krueger series to n^6, Karney 2011), the UTM
// grid built on it, and the local frame of lanelet2's UtmProjector that the INTERACTION tools
// use to turn map lat/lon into track x/y. Angles in degrees, distances in metres.
#include <Eigen/Core>

namespace gohome::geo {

struct LatLon {
  double lat = 0, lon = 0;  // degrees
};

// Raw transverse Mercator about central meridian lon0 with scale k0 (no false easting/northing):
// returns (easting, northing).
Eigen::Vector2d tm_forward(const LatLon& p, double lon0_deg, double k0);
LatLon tm_inverse(const Eigen::Vector2d& en, double lon0_deg, double k0);

// UTM zone 1..60 whose 6 degree band holds lon (lat is ignored: no Norway/Svalbard exceptions,
// which the maps here, around (0, 0), never reach).
int utm_zone(double lon_deg);
// UTM in a given zone and hemisphere convention (false easting 500 km; false northing 10000 km
// when north is false). Points outside the zone's band are projected with that zone anyway.
Eigen::Vector2d utm_forward(const LatLon& p, int zone, bool north);
LatLon utm_inverse(const Eigen::Vector2d& en, int zone, bool north);

// lanelet2's UtmProjector(origin) with its default offset: x/y = UTM(p) - UTM(origin), both in
// the origin's zone and hemisphere.
class UtmLocalProjector {
 public:
  explicit UtmLocalProjector(const LatLon& origin);
  Eigen::Vector2d forward(const LatLon& p) const;
  LatLon inverse(const Eigen::Vector2d& xy) const;
  int zone() const { return zone_; }
  bool north() const { return north_; }

 private:
  int zone_;
  bool north_;
  Eigen::Vector2d offset_;
};

}  // namespace gohome::geo
