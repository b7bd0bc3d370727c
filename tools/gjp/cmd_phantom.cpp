// gjp phantom: rasterise the modified Shepp-Logan phantom or a cylinder.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

#include "cli.h"
#include "gjp/image_io.h"
#include "gjp/phantom.h"
#include "gjp/volume_output.h"
#include "memory_limit.h"

namespace gjp::cli {

namespace {

struct PhantomOptions {
    std::string shape, kind = "shepp-logan", voxel_size = "1", out;
    int supersample = 5;
    MemoryLimitOption memory;
};

// A volume larger than the memory limit, written through a memory map (of
// the .raw output, or of a .tif or .exr output's scratch .raw:
// SlabbedVolumeOutput) a slab of planes at a time (each slab a quarter of
// the limit at most).
void write_in_slabs(const PhantomOptions &o, const VolumeGrid &grid,
                    void (*planes)(const VolumeGrid &, int, int64_t, int64_t, float *)) {
    const size_t plane = size_t(grid.shape[0] * grid.shape[1]);
    const int64_t per_slab = std::max<int64_t>(1, int64_t(0.25 * o.memory.bytes() / (4.0 * double(plane))));
    SlabbedVolumeOutput out(o.out, grid.shape);
    const auto t0 = std::chrono::steady_clock::now();
    for (int64_t z0 = 0; z0 < grid.shape[2]; z0 += per_slab) {
        const int64_t n = std::min(per_slab, grid.shape[2] - z0);
        planes(grid, o.supersample, z0, n, out.data() + size_t(z0) * plane);
        out.flush(size_t(z0) * plane, size_t(n) * plane);
        std::fprintf(stderr, "phantom: planes %lld .. %lld of %lld, %.1f s\n", (long long)z0, (long long)(z0 + n - 1),
                     (long long)grid.shape[2], seconds_since(t0));
    }
    out.commit();
}

void run_phantom(const PhantomOptions &o) {
    VolumeGrid grid;
    grid.shape = parse_list<3, int64_t>(o.shape, "--shape");
    grid.spacing = parse_list<3, double>(o.voxel_size, "--voxel-size");
    for (int64_t n : grid.shape)
        if (n <= 0) throw Error("--shape must be positive, got " + o.shape);
    if (o.kind != "shepp-logan" && o.kind != "cylinder")
        throw Error("--kind must be shepp-logan or cylinder, got '" + o.kind + "'");
    const bool sl = o.kind == "shepp-logan";
    if (4.0 * double(grid.voxels()) > o.memory.bytes()) {
        write_in_slabs(o, grid, sl ? shepp_logan_planes : cylinder_planes);
    } else {
        write_volume(o.out, sl ? shepp_logan(grid, o.supersample) : cylinder(grid, o.supersample));
    }
    std::fprintf(stderr, "wrote %s phantom %s to %s\n", o.kind.c_str(), shape_text(grid.shape).c_str(), o.out.c_str());
}

}  // namespace

void register_phantom(CLI::App &app) {
    auto o = std::make_shared<PhantomOptions>();
    auto *cmd = app.add_subcommand("phantom", "rasterise a test volume");
    cmd->add_option("--shape", o->shape, "N or NX,NY,NZ")->required();
    cmd->add_option("--kind", o->kind, "shepp-logan (Schabel's phantom3d table, after Toft) or cylinder");
    cmd->add_option("--supersample", o->supersample, "K: K^3 samples per voxel (default 5)");
    cmd->add_option("--voxel-size", o->voxel_size, "SX,SY,SZ mm");
    cmd->add_option("--out", o->out, "output file (.raw, .tif, .exr)")->required();
    o->memory.add_to(cmd);
    cmd->callback([o] { run_phantom(*o); });
}

}  // namespace gjp::cli
