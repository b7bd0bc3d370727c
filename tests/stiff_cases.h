#pragma once
// The stiff and extreme cases of the accuracy suite (test_stiff.cpp) as scenes
// and ray lists, shared by every suite that runs them (test_adjoint.cpp).
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "gjp/scene.h"
#include "test_util.h"

namespace gjp::test::stiff {

using namespace test::vec3;

// Rodrigues: v rotated by angle t about the unit axis w.
inline Vec3 rotate(Vec3 v, Vec3 w, double t) {
    w = unit(w);
    return add(add(scale(v, std::cos(t)), scale(cross(w, v), std::sin(t))), scale(w, dot(w, v) * (1.0 - std::cos(t))));
}

// 12 x 10 x 8 voxels of 0.5 x 1 x 2 mm at (0.25, -0.5, 1) mm: every number
// a power of two times a small integer, so grid coordinates stay exact.
inline VolumeGrid dyadic_grid() {
    VolumeGrid g;
    g.shape = {12, 10, 8};
    g.spacing = {0.5, 1.0, 2.0};
    g.offset = {0.25, -0.5, 1.0};
    return g;
}
// The same shape with spacings and offsets that are not exact in binary.
inline VolumeGrid inexact_grid() {
    VolumeGrid g;
    g.shape = {12, 10, 8};
    g.spacing = {0.8, 1.1, 1.3};
    g.offset = {0.7, -0.3, 0.2};
    return g;
}

inline Vec3 grid_dir_to_mm(const VolumeGrid &grid, Vec3 d) {
    return {d[0] * grid.spacing[0], d[1] * grid.spacing[1], d[2] * grid.spacing[2]};
}
inline double extent_mm(const VolumeGrid &grid) {
    Vec3 e{};
    for (int k = 0; k < 3; k++) e[k] = double(grid.shape[k]) * grid.spacing[k];
    return norm(e);
}

// ---- scenes ----------------------------------------------------------------

// One ray given in grid coordinates: a point q of the ray and its direction.
struct GridRay {
    Vec3 q, d;
};

// A scene of one view per ray with a 1 x 1 detector. Cone: source `before`
// mm before q, pixel (the detector centre) `after` mm beyond it. Parallel:
// ray direction d, the detector centre q.
inline Scene ray_scene(BeamKind beam, const VolumeGrid &grid, const std::vector<GridRay> &rays, double before = 0.0,
                       double after = 0.0) {
    if (before <= 0.0) before = 4.0 * extent_mm(grid);
    if (after <= 0.0) after = 2.0 * extent_mm(grid);
    Scene s;
    s.name = "rays";
    s.beam = beam;
    s.volume = grid;
    s.detector.rows = 1;
    s.detector.cols = 1;
    for (const GridRay &ray : rays) {
        const Vec3 q = grid_point(grid, ray.q);
        const Vec3 r = grid_dir_to_mm(grid, ray.d);
        const Vec3 n = unit(r);
        const auto [u, v] = normal_basis(n);
        Vec3 first, d;
        if (beam == BeamKind::cone) {
            // Source and pixel at power-of-two multiples of r: with q and r
            // dyadic, pixel - source = r (2^j + 2^k) exactly, so a tie of
            // |r_k| stays a tie in the pipeline's input.
            first = sub(q, scale(r, std::exp2(std::ceil(std::log2(before / norm(r))))));
            d = add(q, scale(r, std::exp2(std::ceil(std::log2(after / norm(r))))));
        } else {
            first = r;
            d = q;
        }
        s.views.push_back({first[0], first[1], first[2], d[0], d[1], d[2], u[0], u[1], u[2], v[0], v[1], v[2]});
    }
    return s;
}

// A cone or parallel scene looking at the volume from `n_views` random
// directions, with randomly rotated and (cone) tilted detectors whose
// rows x cols pixels cover the volume. Cone: source at `sod_factor` times the
// volume's half diagonal from its centre, the detector as far beyond it.
inline Scene random_scene(BeamKind beam, const VolumeGrid &grid, int n_views, uint32_t seed, int64_t rows = 12,
                          int64_t cols = 14, double sod_factor = 3.0, bool tilt = true) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    const double half = 0.5 * extent_mm(grid);
    Scene s;
    s.name = "random";
    s.beam = beam;
    s.volume = grid;
    s.detector.rows = rows;
    s.detector.cols = cols;
    for (int k = 0; k < n_views; k++) {
        const Vec3 n = unit({gauss(rng), gauss(rng), gauss(rng)});
        const auto [e1, e2] = normal_basis(n);
        const double spin = 2.0 * M_PI * uni(rng);
        Vec3 u = add(scale(e1, std::cos(spin)), scale(e2, std::sin(spin)));
        Vec3 v = cross(n, u);
        if (tilt && beam == BeamKind::cone) {
            // tilt the detector out of the plane normal to the central ray
            u = unit(add(u, scale(n, 0.4 * (uni(rng) - 0.5))));
            v = unit(add(v, scale(n, 0.4 * (uni(rng) - 0.5))));
        }
        const Vec3 c = grid.offset;
        // jitter the central ray off the volume centre
        const Vec3 jitter = scale(add(scale(e1, uni(rng) - 0.5), scale(e2, uni(rng) - 0.5)), 0.2 * half);
        if (beam == BeamKind::cone) {
            const double sod = sod_factor * half;
            const Vec3 src = add(add(c, jitter), scale(n, -sod));
            const Vec3 d = add(add(c, jitter), scale(n, sod));
            const double mag = 2.0;  // detector as far beyond the centre as the source before it
            const double du = 2.2 * half * mag / double(cols), dv = 2.2 * half * mag / double(rows);
            u = scale(u, du);
            v = scale(v, dv);
            s.views.push_back({src[0], src[1], src[2], d[0], d[1], d[2], u[0], u[1], u[2], v[0], v[1], v[2]});
        } else {
            const double du = 2.2 * half / double(cols), dv = 2.2 * half / double(rows);
            u = scale(u, du);
            v = scale(v, dv);
            const Vec3 d = add(c, jitter);
            s.views.push_back({n[0], n[1], n[2], d[0], d[1], d[2], u[0], u[1], u[2], v[0], v[1], v[2]});
        }
    }
    return s;
}

struct AxisRay {
    int m, sign;
    double c1, c2;
    std::string what;
};

inline std::vector<AxisRay> axis_rays(const VolumeGrid &grid) {
    std::vector<AxisRay> out;
    for (int m = 0; m < 3; m++) {
        const double n1 = double(grid.shape[(m + 1) % 3]), n2 = double(grid.shape[(m + 2) % 3]);
        const std::vector<std::pair<std::array<double, 2>, std::string>> spots{
            {{0.37 * (n1 - 1) + 0.13, 0.61 * (n2 - 1) + 0.07}, "generic"},
            {{2.0, n2 - 2.0}, "on voxel centres in both (floor == ceil)"},
            {{2.0, 0.61 * (n2 - 1) + 0.07}, "on voxel centres in one"},
            {{0.37 * (n1 - 1) + 0.13, 3.0}, "on voxel centres in the other"},
            {{1.5, 2.5}, "half way in both"},
            {{1.5, 2.0}, "half way and on centres"},
            {{0.0, n2 - 1.0}, "on the outer centres"},
            {{-0.5, 0.61 * (n2 - 1) + 0.07}, "along the lower face (half the first layer)"},
            {{n1 - 0.5, 2.0}, "along the upper face, on centres"},
            {{-0.5, -0.5}, "along the lower edge (a quarter)"},
            {{n1 - 0.5, n2 - 0.5}, "along the upper edge"},
            {{-0.75, 1.2}, "inside the zero border"},
            {{-1.0, 2.3}, "one voxel out (nothing)"},
            {{n1, 2.0}, "one voxel out above (nothing)"},
            {{-1.0, -1.0}, "one voxel out of an edge (nothing)"},
            {{-0.5, n2}, "face share in one, one voxel out in the other (nothing)"},
            {{-7.0, 2.0}, "a miss (nothing)"},
        };
        for (int sign : {1, -1})
            for (const auto &sp : spots)
                out.push_back({m, sign, sp.first[0], sp.first[1],
                               std::string("along ") + (sign > 0 ? "+" : "-") + "xyz"[m] + ", " + sp.second});
    }
    return out;
}

// 10^3 cube of 1 mm voxels and a 16 x 8 x 4 grid of 0.5 x 1 x 2 mm (a cube
// of 8 mm whose grid-unit ties are world-space ties of a different angle).
// The rays of axis_rays as points and directions.
inline std::vector<GridRay> axis_grid_rays(const VolumeGrid &grid, const std::vector<AxisRay> &rays) {
    std::vector<GridRay> out;
    for (const AxisRay &a : rays) {
        Vec3 q{}, d{};
        q[a.m] = 0.5 * double(grid.shape[a.m] - 1);
        q[(a.m + 1) % 3] = a.c1;
        q[(a.m + 2) % 3] = a.c2;
        d[a.m] = double(a.sign);
        out.push_back({q, d});
    }
    return out;
}

inline VolumeGrid cube_grid() {
    VolumeGrid g;
    g.shape = {10, 10, 10};
    return g;
}
inline VolumeGrid aniso_cube_grid() {
    VolumeGrid g;
    g.shape = {16, 8, 4};
    g.spacing = {0.5, 1.0, 2.0};
    g.offset = {-0.5, 0.25, 0.5};
    return g;
}

inline const std::vector<Vec3> &tie_offsets() {
    static const std::vector<Vec3> o{{0, 0, 0}, {0.25, -0.125, 0.375}, {0.5, 0.5, 0}};
    return o;
}
inline const std::vector<Vec3> &tie_directions() {
    static const std::vector<Vec3> d{{1, 1, 0},   {1, -1, 0},   {-1, 1, 0}, {-1, -1, 0}, {1, 0, 1},
                                     {-1, 0, 1},  {0, 1, 1},    {0, 1, -1}, {1, 1, 1},   {1, -1, 1},
                                     {-1, 1, -1}, {-1, -1, -1}, {1, 1, -1}};
    return d;
}

// The tie rays: each tie direction through the centre and two offsets.
inline std::vector<GridRay> tie_grid_rays(const VolumeGrid &grid) {
    const Vec3 centre{0.5 * double(grid.shape[0] - 1), 0.5 * double(grid.shape[1] - 1),
                      0.5 * double(grid.shape[2] - 1)};
    std::vector<GridRay> rays;
    for (const Vec3 &d : tie_directions())
        for (const Vec3 &off : tie_offsets()) rays.push_back({add(centre, off), d});
    return rays;
}

struct TurnCase {
    Vec3 d, axis;
    bool planar;  // a tie of two axes with the third component 0
};
inline std::vector<TurnCase> turn_cases() {
    return {
        {{1, 1, 0}, {0, 0, 1}, true},    {{1, -1, 0}, {0, 0, 1}, true},  {{1, 0, 1}, {0, 1, 0}, true},
        {{0, 1, 1}, {1, 0, 0}, true},    {{0, -1, 1}, {1, 0, 0}, true},  {{1, 1, 1}, {1, 2, -3}, false},
        {{1, 1, 1}, {-3, 1, 2}, false},  {{1, 1, 1}, {2, -3, 1}, false}, {{-1, 1, 1}, {1, 3, -2}, false},
        {{1, -1, -1}, {3, 1, 2}, false},
    };
}

// The turned directions of turn_cases(): -1e-6, 0, +1e-6 rad.
inline constexpr double kTurnAngles[3] = {-1e-6, 0.0, 1e-6};
// Dyadic pivots (exact in the pipeline's input): the centre and two offsets.
inline std::vector<Vec3> turn_pivots(const VolumeGrid &grid) {
    const Vec3 centre{0.5 * double(grid.shape[0] - 1), 0.5 * double(grid.shape[1] - 1),
                      0.5 * double(grid.shape[2] - 1)};
    return {centre, add(centre, Vec3{0.25, -0.125, 0.375}), add(centre, Vec3{0.375, 0.125, -0.25})};
}
// Per case, per pivot, per turn angle: one ray.
inline std::vector<GridRay> turn_grid_rays(const VolumeGrid &grid) {
    std::vector<GridRay> rays;
    for (const TurnCase &c : turn_cases())
        for (const Vec3 &pivot : turn_pivots(grid))
            for (double t : kTurnAngles) rays.push_back({pivot, rotate(c.d, c.axis, t)});
    return rays;
}

// Grazing oblique rays at the edges and corners of the dyadic grid, and misses.
struct GrazingRay {
    GridRay ray;
    bool nothing;  // one voxel out or more: exactly 0
    std::string what;
};
inline std::vector<GrazingRay> grazing_rays() {
    const VolumeGrid grid = dyadic_grid();
    const Vec3 hi{double(grid.shape[0]), double(grid.shape[1]), double(grid.shape[2])};
    return {
        {{{-0.5, -0.5, -0.5}, {1, -1, -1}}, true, "through the lower corner, leaving (one voxel out at x = 0)"},
        {{{-0.5, -0.5, -0.5}, {1, -0.5, -0.5}}, false, "touching the lower corner, leaving slowly"},
        {{{-0.5, -0.5, -0.5}, {1, 1, 1}}, false, "through the lower corner, entering"},
        {{{-1, -1, -1}, {1, -1, -1}}, true, "one voxel off the corner, leaving"},
        {{{hi[0], hi[1], hi[2]}, {1, -1, 1}}, true, "one voxel off the upper corner"},
        {{{hi[0] - 0.5, hi[1] - 0.5, 3.0}, {1, -1, 0}},
         true,
         "touching the upper x-y edge at 45 degrees (one voxel out at x = N-1)"},
        {{{hi[0] - 0.5, hi[1] - 0.5, 3.0}, {1, -0.5, 0}}, false, "touching the upper x-y edge, leaving slowly"},
        {{{hi[0], hi[1], 3.0}, {1, -1, 0}}, true, "one voxel off the upper x-y edge"},
        {{{-0.5, 4.0, -0.5}, {1, 0, -1}}, true, "touching the lower x-z edge at 45 degrees (one voxel out at x = 0)"},
        {{{-0.5, 4.0, -0.5}, {1, 0, -0.5}}, false, "touching the lower x-z edge, leaving slowly"},
        {{{-0.5, 4.0, -0.5}, {1, 0, 0.5}}, false, "through the lower x-z edge, entering"},
        {{{5.0, -0.5, 3.3}, {1, 0, 0.125}}, false, "along the lower y face, slightly oblique"},
        {{{5.0, -1.0, 3.3}, {1, 0, 0.125}}, true, "one voxel below the y face, oblique"},
        {{{5.0, -1.0, -1.0}, {1, 0, 0}}, true, "along the edge line one voxel out"},
        {{{5.0, 20.0, 3.5}, {1, 0.1, 0.05}}, true, "a miss"},
        {{{-30.0, -30.0, -30.0}, {1, 1, -1}}, true, "a far miss"},
    };
}

// 24 x 20 x 16 voxels of 1 mm; central direction oblique; the detector 30 mm
// beyond the centre; pixels sized so that the pixel grid seen at the volume
// centre is 1.25 mm whatever the distance (so the parallel twin is the same
// pixel grid at the centre, and the difference is only the rays' angles).
inline VolumeGrid far_grid() {
    VolumeGrid g;
    g.shape = {24, 20, 16};
    g.offset = {3.0, -2.0, 1.0};
    return g;
}
inline const Vec3 kFarDir = unit({std::cos(0.5) * std::cos(0.2), std::sin(0.5) * std::cos(0.2), std::sin(0.2)});

inline Scene far_scene(BeamKind beam, double distance) {
    const VolumeGrid grid = far_grid();
    const Vec3 n = kFarDir;
    const Vec3 e1 = unit(cross(n, {0, 0, 1})), e2 = unit(cross(n, e1));
    const double after = 30.0, pitch = 1.25;
    Scene s;
    s.name = beam == BeamKind::cone ? "far-cone" : "far-parallel";
    s.beam = beam;
    s.volume = grid;
    s.detector.rows = 30;
    s.detector.cols = 32;
    const Vec3 c = grid.offset;
    if (beam == BeamKind::cone) {
        const double mag = (distance + after) / distance;
        const Vec3 src = add(c, scale(n, -distance)), d = add(c, scale(n, after));
        const Vec3 u = scale(e1, pitch * mag), v = scale(e2, pitch * mag);
        s.views.push_back({src[0], src[1], src[2], d[0], d[1], d[2], u[0], u[1], u[2], v[0], v[1], v[2]});
    } else {
        const Vec3 d = add(c, scale(n, after));
        const Vec3 u = scale(e1, pitch), v = scale(e2, pitch);
        s.views.push_back({n[0], n[1], n[2], d[0], d[1], d[2], u[0], u[1], u[2], v[0], v[1], v[2]});
    }
    return s;
}

// Volume shapes, spacings and offsets (each seen by random_scene).
struct ShapeCase {
    std::string name;
    std::array<int64_t, 3> shape;
    std::array<double, 3> spacing, offset;
};
inline std::vector<ShapeCase> shape_cases() {
    return {ShapeCase{"1x1x1", {1, 1, 1}, {1, 1, 1}, {0, 0, 0}},
            ShapeCase{"1x12x12", {1, 12, 12}, {1, 1, 1}, {0, 0, 0}},
            ShapeCase{"12x1x1", {12, 1, 1}, {1, 1, 1}, {0, 0, 0}},
            ShapeCase{"64x32x8", {64, 32, 8}, {1, 1, 1}, {0, 0, 0}},
            ShapeCase{"aniso", {16, 12, 8}, {0.5, 1.0, 2.0}, {0, 0, 0}},
            ShapeCase{"offset1e5", {16, 12, 8}, {1, 1, 1}, {1e5, -1e5, 1e5}},
            ShapeCase{"aniso_offset1e5", {16, 12, 8}, {0.5, 1.0, 2.0}, {1e5, 1e5, -1e5}}};
}
inline VolumeGrid grid_of(const ShapeCase &c) {
    VolumeGrid grid;
    grid.shape = c.shape;
    grid.spacing = c.spacing;
    grid.offset = c.offset;
    return grid;
}

// A 16^3 volume seen by a circular cone of the given full angle (degrees),
// the source 16 mm off the centre, 5 views.
inline Scene wide_cone_scene(double full_deg) {
    VolumeGrid grid;
    grid.shape = {16, 16, 16};
    const double sod = 16.0, sdd = 40.0;
    const double half_w = sdd * std::tan(0.5 * full_deg * M_PI / 180.0);
    const int64_t n = 24;
    Scene s;
    s.name = "wide";
    s.beam = BeamKind::cone;
    s.volume = grid;
    s.detector = {n, n};
    s.views = circular_cone_rows(sod, sdd, 2.0 * half_w / double(n), 2.0 * half_w / double(n), 5, 360.0);
    return s;
}

// Every case above as a scene of the given beam kind: the stiff case list.
struct NamedScene {
    std::string name;
    Scene scene;
};
inline std::vector<NamedScene> stiff_scenes(BeamKind beam) {
    std::vector<NamedScene> out;
    for (const VolumeGrid &g : {dyadic_grid(), inexact_grid()})
        out.push_back({"axis rays", ray_scene(beam, g, axis_grid_rays(g, axis_rays(g)))});
    for (const VolumeGrid &g : {cube_grid(), aniso_cube_grid()}) {
        out.push_back({"ties", ray_scene(beam, g, tie_grid_rays(g))});
        out.push_back({"turns through ties", ray_scene(beam, g, turn_grid_rays(g))});
    }
    std::vector<GridRay> grazing;
    for (const GrazingRay &g : grazing_rays()) grazing.push_back(g.ray);
    out.push_back({"grazing rays", ray_scene(beam, dyadic_grid(), grazing)});
    if (beam == BeamKind::cone) {
        for (double d : {1e2, 1e4, 1e7}) out.push_back({"far source " + std::to_string(d), far_scene(beam, d)});
        for (double deg : {60.0, 150.0}) out.push_back({"wide cone " + std::to_string(deg), wide_cone_scene(deg)});
        for (double f : {1.2, 20.0})
            out.push_back({"random orientations", random_scene(beam, inexact_grid(), 6, 53u, 17, 19, f)});
    } else {
        out.push_back({"far source (parallel)", far_scene(beam, 0.0)});
        out.push_back({"random orientations", random_scene(beam, inexact_grid(), 6, 59u, 17, 19)});
    }
    for (const ShapeCase &c : shape_cases()) out.push_back({"shape " + c.name, random_scene(beam, grid_of(c), 6, 41u)});
    return out;
}

}  // namespace gjp::test::stiff
