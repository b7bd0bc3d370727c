#include "bench_inputs.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "cli.h"
#include "gjp/analytic.h"
#include "gjp/image_io.h"
#include "gjp/phantom.h"

namespace gjp::cli::bench {

namespace fs = std::filesystem;

// A key of a scene's geometry, grid and detector (names the cached files).
static std::string scene_key(const Scene &s) {
    uint64_t h = 1469598103934665603ull;
    auto mix = [&](const void *p, size_t n) {
        for (size_t i = 0; i < n; i++) h = (h ^ static_cast<const unsigned char *>(p)[i]) * 1099511628211ull;
    };
    for (const GeometryRow &g : s.views) mix(g.data(), sizeof(double) * g.size());
    mix(s.volume.shape.data(), sizeof(int64_t) * 3);
    mix(s.volume.spacing.data(), sizeof(double) * 3);
    mix(s.volume.offset.data(), sizeof(double) * 3);
    mix(&s.detector, sizeof s.detector);
    const int beam = int(s.beam);
    mix(&beam, sizeof beam);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%016llx", (unsigned long long)h);
    return buf;
}

Projections cached_analytic(const Scene &s, const std::string &dir) {
    const std::string path = dir + "/analytic_" + scene_key(s) + ".raw";
    if (fs::exists(path)) {
        std::fprintf(stderr, "analytic projections from the cache %s\n", path.c_str());
        return read_projections(path, {s.n_angles(), s.detector.rows, s.detector.cols});
    }
    std::fprintf(stderr, "analytic projections of the phantom (%lld views, 8x8 rays per pixel) ...\n",
                 (long long)s.n_angles());
    const auto t0 = std::chrono::steady_clock::now();
    Projections p = analytic_projections(s, 8);
    write_projections(path, p);
    std::fprintf(stderr, "  %.1f s, cached in %s\n", seconds_since(t0), path.c_str());
    return p;
}

Volume cached_phantom(const Scene &s, const std::string &dir) {
    Scene grid_only = s;
    grid_only.views.clear();
    grid_only.detector = {0, 0};
    const std::string path = dir + "/phantom_" + scene_key(grid_only) + ".raw";
    if (fs::exists(path)) return read_volume(path, s.volume.shape);
    std::fprintf(stderr, "rasterising the Shepp-Logan phantom on %s (5^3 samples per voxel) ...\n",
                 shape_text(s.volume.shape).c_str());
    Volume v = shepp_logan(s.volume, 5);
    write_volume(path, v);
    return v;
}

}  // namespace gjp::cli::bench
