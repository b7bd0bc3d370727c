#pragma once
// Small double-precision 3-vector helpers shared by the runtime's geometry
// code (scene checks, pipeline geometry, analytic line integrals).
#include <array>
#include <cmath>

namespace gjp::vec3 {

using Vec3 = std::array<double, 3>;

inline double dot(const Vec3 &a, const Vec3 &b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline double norm(const Vec3 &a) {
    return std::sqrt(dot(a, a));
}
inline Vec3 cross(const Vec3 &a, const Vec3 &b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
// a + s b
inline Vec3 add(const Vec3 &a, const Vec3 &b, double s = 1.0) {
    return {a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]};
}
inline Vec3 scaled(const Vec3 &a, double s) {
    return {s * a[0], s * a[1], s * a[2]};
}
inline Vec3 normalised(const Vec3 &a) {
    return scaled(a, 1.0 / norm(a));
}
// The part of `a` normal to the unit vector n.
inline Vec3 normal_part(const Vec3 &a, const Vec3 &n) {
    return add(a, n, -dot(a, n));
}

}  // namespace gjp::vec3
