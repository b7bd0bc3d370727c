// The pipelines' geometry input, prepared in double precision.
//
// A direct float32 evaluation of p = a + (i - a_m) rt with a the source loses
// the ray's position when the source is far from the volume (a_m rt cancels
// against a). Instead every ray is anchored where it crosses the plane through
// the volume centre C normal to the central ray, and everything large is
// subtracted here, in double, once per projection (common/gjp/ray_family.h).
#include <cmath>

#include "gjp/ray_family.h"
#include "gjp/scene.h"
#include "vec3.h"

namespace gjp {

namespace {

using namespace vec3;

}  // namespace

int pipeline_geometry_row_size() {
    return ray_family::size;
}

std::vector<float> pipeline_geometry(const Scene &scene) {
    namespace rf = ray_family;
    const VolumeGrid &grid = scene.volume;
    auto point = [&](const GeometryRow &g, int first) { return grid.to_grid({g[first], g[first + 1], g[first + 2]}); };
    auto direction = [&](const GeometryRow &g, int first) {
        return Vec3{g[first] / grid.spacing[0], g[first + 1] / grid.spacing[1], g[first + 2] / grid.spacing[2]};
    };
    const Vec3 centre = {0.5 * double(grid.shape[0] - 1), 0.5 * double(grid.shape[1] - 1),
                         0.5 * double(grid.shape[2] - 1)};
    const double half_cols = 0.5 * double(scene.detector.cols - 1), half_rows = 0.5 * double(scene.detector.rows - 1);

    std::vector<float> out(scene.views.size() * rf::size, 0.0f);
    for (size_t k = 0; k < scene.views.size(); k++) {
        const GeometryRow &g = scene.views[k];
        const Vec3 u = direction(g, 6), v = direction(g, 9);
        const Vec3 pixel00 = add(add(point(g, 3), u, -half_cols), v, -half_rows);
        Vec3 B, A00, Au, Av, n;
        double s00 = 1.0, su = 0.0, sv = 0.0, h = 1.0;
        if (scene.beam == BeamKind::cone) {
            const Vec3 source = point(g, 0);
            Vec3 central = add(point(g, 3), source, -1.0);  // the central ray
            // Where the rows step exactly along z (circular and helical scans,
            // in the pipelines' axes), the anchor plane is made to contain z:
            // then every row of a column gets bit-identical in-plane numbers
            // (Av and sv zero in x and y), the column-shared form's condition,
            // even where the detector sits off-centre along z.
            if (v[0] == 0.0 && v[1] == 0.0 && std::abs(central[2]) < 0.5 * std::hypot(central[0], central[1]))
                central[2] = 0.0;
            n = normalised(central);
            h = dot(n, add(centre, source, -1.0));
            // source = B - h n, with B - centre normal to n (small: zero when
            // the central ray passes through the volume centre).
            B = add(centre, normal_part(add(source, centre, -1.0), n));
            const Vec3 d00 = add(pixel00, source, -1.0);
            A00 = normal_part(d00, n);
            Au = normal_part(u, n);
            Av = normal_part(v, n);
            s00 = dot(n, d00);
            su = dot(n, u);
            sv = dot(n, v);
        } else {
            n = direction(g, 0);
            const Vec3 unit = normalised(n);
            B = add(centre, normal_part(add(pixel00, centre, -1.0), unit));
            A00 = {0.0, 0.0, 0.0};
            Au = normal_part(u, unit);
            Av = normal_part(v, unit);
        }
        float *row = &out[k * rf::size];
        for (int i = 0; i < 3; i++) {
            row[rf::B + i] = float(B[i]);
            row[rf::A00 + i] = float(A00[i]);
            row[rf::Au + i] = float(Au[i]);
            row[rf::Av + i] = float(Av[i]);
            row[rf::n + i] = float(n[i]);
        }
        row[rf::s00] = float(s00);
        row[rf::su] = float(su);
        row[rf::sv] = float(sv);
        row[rf::h] = float(h);
    }
    return out;
}

}  // namespace gjp
