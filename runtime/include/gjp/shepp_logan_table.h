#pragma once
// The ellipsoids of the 3D modified Shepp-Logan phantom, shared by the
// rasteriser (phantom.cpp) and analytic line integrals.
//
// Source: the "Modified Shepp-Logan" table of Matthias Schabel's MATLAB
// phantom3d (after Toft 1996 and Kak & Slaney), in the normalised cube
// [-1, 1]^3. Columns: A a b c x0 y0 z0 phi theta psi (angles in degrees):
//    1    .6900 .920 .810   0     0     0     0   0  0
//   -.8   .6624 .874 .780   0   -.0184  0     0   0  0
//   -.2   .1100 .310 .220  .22    0     0   -18   0 10
//   -.2   .1600 .410 .280 -.22    0     0    18   0 10
//    .1   .2100 .250 .410   0    .35  -.15    0   0  0
//    .1   .0460 .046 .050   0    .1    .25    0   0  0
//    .1   .0460 .046 .050   0   -.1    .25    0   0  0
//    .1   .0460 .023 .050 -.08  -.605   0     0   0  0
//    .1   .0230 .023 .020   0   -.606   0     0   0  0
//    .1   .0230 .046 .020  .06  -.605   0     0   0  0
#include <array>
#include <vector>

namespace gjp {

struct Ellipsoid {
    double density, a, b, c, x0, y0, z0, phi_deg, theta_deg, psi_deg;
};

// The 10 ellipsoids above, in that order.
const std::vector<Ellipsoid> &modified_shepp_logan();

// phantom3d's z-x-z Euler rotation R(phi, theta, psi), row-major:
//   R = [ cpsi*cphi-ctheta*sphi*spsi,  cpsi*sphi+ctheta*cphi*spsi,  spsi*stheta;
//        -spsi*cphi-ctheta*sphi*cpsi, -spsi*sphi+ctheta*cphi*cpsi,  cpsi*stheta;
//         stheta*sphi,                -stheta*cphi,                  ctheta ]
std::array<double, 9> rotation(const Ellipsoid &e);

// Whether the normalised point (x, y, z) lies in e: with q = R (x, y, z),
// ((q0-x0)/a)^2 + ((q1-y0)/b)^2 + ((q2-z0)/c)^2 <= 1.
bool inside(const Ellipsoid &e, double x, double y, double z);

}  // namespace gjp
