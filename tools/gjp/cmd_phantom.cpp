// gjp phantom: rasterise the modified Shepp-Logan phantom or a cylinder.
#include <cstdio>
#include <memory>

#include "cli.h"
#include "gjp/image_io.h"
#include "gjp/phantom.h"

namespace gjp::cli {

namespace {

struct PhantomOptions {
    std::string shape, kind = "shepp-logan", voxel_size = "1", out;
    int supersample = 5;
};

void run_phantom(const PhantomOptions &o) {
    VolumeGrid grid;
    grid.shape = parse_list<3, int64_t>(o.shape, "--shape");
    grid.spacing = parse_list<3, double>(o.voxel_size, "--voxel-size");
    for (int64_t n : grid.shape)
        if (n <= 0) throw Error("--shape must be positive, got " + o.shape);
    Volume v;
    if (o.kind == "shepp-logan") v = shepp_logan(grid, o.supersample);
    else if (o.kind == "cylinder") v = cylinder(grid, o.supersample);
    else throw Error("--kind must be shepp-logan or cylinder, got '" + o.kind + "'");
    write_volume(o.out, v);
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
    cmd->callback([o] { run_phantom(*o); });
}

}  // namespace gjp::cli
