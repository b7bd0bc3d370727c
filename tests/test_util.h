#pragma once
// Helpers shared by the GoogleTest suites: test volumes, small scenes, the
// variants that fit a scene, message checks, small 3-vector algebra, ray/box
// geometry in double and a relative l2 of projections.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "gjp/arrays.h"
#include "gjp/opencl_devices.h"
#include "gjp/registry.h"
#include "gjp/scene.h"
#include "gjp/scene_analysis.h"

namespace gjp {
// gtest prints a variant parameter by its name.
inline void PrintTo(const Variant &v, std::ostream *os) {
    *os << v.name;
}
}  // namespace gjp

// Small 3-vector algebra in double (mm or grid units), independent of gjp.
// A suite brings it in with `using namespace test::vec3;`.
namespace gjp::test::vec3 {
using Vec3 = std::array<double, 3>;

inline Vec3 add(Vec3 a, Vec3 b) {
    return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline Vec3 sub(Vec3 a, Vec3 b) {
    return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Vec3 scale(Vec3 a, double s) {
    return {a[0] * s, a[1] * s, a[2] * s};
}
inline double dot(Vec3 a, Vec3 b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline Vec3 cross(Vec3 a, Vec3 b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(Vec3 a) {
    return std::sqrt(dot(a, a));
}
inline Vec3 unit(Vec3 a) {
    return scale(a, 1.0 / norm(a));
}

// Two unit vectors (e1, e2) with e1 = unit(n x h), e2 = unit(n x e1), h = z
// unless n is close to it (then x): a detector basis normal to the unit n.
inline std::array<Vec3, 2> normal_basis(Vec3 n) {
    const Vec3 helper = std::abs(n[2]) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
    const Vec3 e1 = unit(cross(n, helper));
    return {e1, unit(cross(n, e1))};
}

// The driving axis of a direction in grid units: the largest |d_k| (the first
// such k on a tie).
inline int driving_axis(Vec3 d) {
    int m = 0;
    for (int k = 1; k < 3; k++)
        if (std::abs(d[k]) > std::abs(d[m])) m = k;
    return m;
}
}  // namespace gjp::test::vec3

namespace gjp::test {

// Uniform [0, 1) values, fixed seed (reproducible across runs and machines).
inline Volume random_volume(std::array<int64_t, 3> shape, uint32_t seed = 12345u) {
    Volume v(shape);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(0.0f, 1.0f);
    for (float &x : v.data) x = dist(rng);
    return v;
}

// Projections of the scene's shape, uniform [0, 1) values, fixed seed.
inline Projections random_projections(const Scene &s, uint32_t seed) {
    Projections p(s.n_angles(), s.detector.rows, s.detector.cols);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(0.0f, 1.0f);
    for (float &x : p.data) x = dist(rng);
    return p;
}

// A small anisotropic, off-centre volume: 24 x 20 x 16 voxels of
// 0.9 x 1.1 x 1.3 mm, centred at (1.5, -2.0, 0.7) mm.
inline VolumeGrid small_grid() {
    VolumeGrid g;
    g.shape = {24, 20, 16};
    g.spacing = {0.9, 1.1, 1.3};
    g.offset = {1.5, -2.0, 0.7};
    return g;
}

// 12 views over 360 degrees on a 20-row x 24-column detector.
// Cone: SOD 60 mm, SDD 120 mm, 3.0 x 2.5 mm pixels (some rays leave through
// the top and bottom faces). Parallel: 1.6 x 1.2 mm pixels.
inline Scene small_scene(BeamKind beam) {
    Scene s;
    s.name = beam == BeamKind::cone ? "small-cone" : "small-parallel";
    s.beam = beam;
    s.volume = small_grid();
    s.detector.rows = 20;
    s.detector.cols = 24;
    s.views =
        beam == BeamKind::cone ? circular_cone_rows(60.0, 120.0, 3.0, 1.0, 12) : circular_parallel_rows(1.6, 1.2, 12);
    return s;
}

// A named scene keeping only the listed views.
inline Scene subset_of_named(const std::string &name, const std::vector<int> &keep) {
    Scene full = named_scene(name);
    Scene s = full;
    s.views.clear();
    for (int k : keep) s.views.push_back(full.views.at(static_cast<size_t>(k)));
    return s;
}

// The scene on a grid of another shape (the same spacing and centre).
inline Scene with_grid_shape(Scene s, std::array<int64_t, 3> shape) {
    s.volume.shape = shape;
    return s;
}

// The detector turned by `degrees` in its own plane: its rows no longer step
// along one volume axis, so only the generic form runs the scene.
inline Scene tilted(Scene s, double degrees) {
    const double a = degrees * M_PI / 180.0, c = std::cos(a), t = std::sin(a);
    for (GeometryRow &g : s.views)
        for (int k = 0; k < 3; k++) {
            const double u = g[size_t(6 + k)], v = g[size_t(9 + k)];
            g[size_t(6 + k)] = c * u + t * v;
            g[size_t(9 + k)] = -t * u + c * v;
        }
    return s;
}

// World axes rotated cyclically: the old axis k becomes axis (k + shift) % 3,
// so a scan about z becomes one about x (shift 1) or y (shift 2). A rotation,
// not a mirror: the geometry stays right-handed.
inline Scene rotate_axes(const Scene &s, int shift) {
    Scene out = s;
    for (int k = 0; k < 3; k++) {
        const size_t to = size_t((k + shift) % 3);
        out.volume.shape[to] = s.volume.shape[size_t(k)];
        out.volume.spacing[to] = s.volume.spacing[size_t(k)];
        out.volume.offset[to] = s.volume.offset[size_t(k)];
    }
    for (size_t v = 0; v < s.views.size(); v++)
        for (size_t part = 0; part < 12; part += 3)
            for (int k = 0; k < 3; k++) out.views[v][part + size_t((k + shift) % 3)] = s.views[v][part + size_t(k)];
    out.name = s.name + (shift == 1 ? " about x" : " about y");
    return out;
}

inline Volume rotate_axes(const Volume &v, int shift) {
    std::array<int64_t, 3> shape{};
    for (int k = 0; k < 3; k++) shape[size_t((k + shift) % 3)] = v.shape[size_t(k)];
    Volume out(shape);
    for (int64_t iz = 0; iz < v.shape[2]; iz++)
        for (int64_t iy = 0; iy < v.shape[1]; iy++)
            for (int64_t ix = 0; ix < v.shape[0]; ix++) {
                int64_t j[3];
                const int64_t i[3] = {ix, iy, iz};
                for (int k = 0; k < 3; k++) j[(k + shift) % 3] = i[k];
                out.data[size_t((j[2] * shape[1] + j[1]) * shape[0] + j[0])] = v.at(ix, iy, iz);
            }
    return out;
}

// The built-in variants of one beam kind.
inline std::vector<Variant> variants_of(BeamKind beam) {
    std::vector<Variant> out;
    for (const Variant &v : builtin_variants())
        if (v.beam == beam) out.push_back(v);
    return out;
}

// Whether a variant's form applies to the scene (a column-shared variant
// refuses scenes whose rows do not step along z or where z drives).
inline bool can_run(const Variant &v, const Scene &s) {
    return variant_can_run(v, analyse_scene(s));
}

inline bool reference_knows(Model model) {
    return model == Model::gjp_lin || model == Model::gjp_spl;
}

inline std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

inline bool contains_ci(const std::string &haystack, const std::string &needle) {
    return lower(haystack).find(lower(needle)) != std::string::npos;
}

// gtest-friendly parameter name: letters, digits and '_' only.
inline std::string param_name(const std::string &s) {
    std::string out;
    for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    return out;
}
inline std::string param_name(Model model) {
    return param_name(to_string(model));
}

// ---- ray/box geometry in double (independent of gjp's to_grid) -----------

// World point (mm) of grid coordinates g.
inline vec3::Vec3 grid_point(const VolumeGrid &grid, vec3::Vec3 g) {
    vec3::Vec3 p{};
    for (int k = 0; k < 3; k++) p[k] = (g[k] - (double(grid.shape[k]) - 1.0) / 2.0) * grid.spacing[k] + grid.offset[k];
    return p;
}

// Length of the line q + t r (mm) inside the voxel box (slab method), in mm.
inline double chord_mm(const VolumeGrid &grid, vec3::Vec3 q, vec3::Vec3 r) {
    double t0 = -1e300, t1 = 1e300;
    for (int k = 0; k < 3; k++) {
        const double lo = grid.offset[k] - 0.5 * double(grid.shape[k]) * grid.spacing[k];
        const double hi = grid.offset[k] + 0.5 * double(grid.shape[k]) * grid.spacing[k];
        if (r[k] == 0.0) {
            if (q[k] <= lo || q[k] >= hi) return 0.0;
            continue;
        }
        double a = (lo - q[k]) / r[k], b = (hi - q[k]) / r[k];
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
    }
    return t1 > t0 ? (t1 - t0) * vec3::norm(r) : 0.0;
}

// The chord argument's precondition (see test_chord_length.cpp), for the line
// qg + t rg in grid coordinates: at the first and last sampling plane of the
// driving axis the in-plane grid coordinates lie within [0, N_k - 1] (linear
// in i, so the ends suffice).
inline bool crosses_driving_faces(const VolumeGrid &grid, vec3::Vec3 qg, vec3::Vec3 rg) {
    const int m = vec3::driving_axis(rg);
    for (double i : {0.0, double(grid.shape[m] - 1)}) {
        const double t = (i - qg[m]) / rg[m];
        for (int k = 0; k < 3; k++) {
            if (k == m) continue;
            const double c = qg[k] + t * rg[k];
            if (c < 0.0 || c > double(grid.shape[k] - 1)) return false;
        }
    }
    return true;
}

// The same for the line q + t r given in mm (converted to grid units here).
inline bool crosses_driving_faces_mm(const VolumeGrid &grid, vec3::Vec3 q, vec3::Vec3 r) {
    vec3::Vec3 qg{}, rg{};
    for (int k = 0; k < 3; k++) {
        qg[k] = (q[k] - grid.offset[k]) / grid.spacing[k] + (double(grid.shape[k]) - 1.0) / 2.0;
        rg[k] = r[k] / grid.spacing[k];
    }
    return crosses_driving_faces(grid, qg, rg);
}

// ---- comparison ----------------------------------------------------------

// Relative l2 difference ||test - ref|| / ||ref||, computed here in double
// (so that a test does not rest on gjp::compare alone). `ref` is the
// reference: the norm divides by it (where it is zero: ||test||).
template <typename R, typename T>
double rel_l2(const std::vector<R> &ref, const std::vector<T> &test) {
    double num = 0.0, den = 0.0;
    for (size_t i = 0; i < ref.size(); i++) {
        const double d = double(test[i]) - double(ref[i]);
        num += d * d;
        den += double(ref[i]) * double(ref[i]);
    }
    return den > 0.0 ? std::sqrt(num / den) : std::sqrt(num);
}
inline double rel_l2(const Projections &ref, const Projections &test) {
    return rel_l2(ref.data, test.data);
}

// gtest parameter name of a beam kind: "cone" / "parallel".
inline std::string beam_name(BeamKind beam) {
    return beam == BeamKind::cone ? "cone" : "parallel";
}

}  // namespace gjp::test
