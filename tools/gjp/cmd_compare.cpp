// gjp compare: the agreement of two projection files, or a volume's error in
// the field of view of a scene.
#include <cstdio>
#include <memory>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/image_io.h"
#include "gjp/phantom.h"
#include "gjp/reconstruction.h"

namespace gjp::cli {

namespace {

struct CompareOptions {
    SceneOptions scene;
    std::string reference, test, shape;
    double tolerance = 1e-5;
};

// With a scene the files are volumes on its grid (the reference may be
// shepp-logan, rasterised there): the relative l2 error in the scene's field of
// view, as gjp reconstruct --reference prints it, for volumes made elsewhere.
void compare_volumes(const CompareOptions &o) {
    const Scene scene = o.scene.build();
    const Volume ref =
        o.reference == "shepp-logan" ? shepp_logan(scene.volume) : read_volume(o.reference, scene.volume.shape);
    const double e = relative_l2(ref, read_volume(o.test, scene.volume.shape), field_of_view(scene));
    std::printf("relative l2 error in the field of view: %.6f\n", e);
}

void run_compare(const CompareOptions &o) {
    if (!o.scene.scene_name.empty() || !o.scene.geometry_file.empty()) return compare_volumes(o);
    std::array<int64_t, 3> shape{0, 0, 0};
    if (!o.shape.empty()) shape = parse_list<3, int64_t>(o.shape, "--shape");
    const Agreement a = compare(read_projections(o.reference, shape), read_projections(o.test, shape), o.tolerance);
    std::printf("%s vs %s: %s\n", o.test.c_str(), o.reference.c_str(), a.summary().c_str());
    if (!a.pass) exit_status = 2;
}

}  // namespace

void register_compare(CLI::App &app) {
    auto o = std::make_shared<CompareOptions>();
    auto *cmd = app.add_subcommand("compare",
                                   "relative l2 and max abs difference of two projection files; with a scene, of a "
                                   "volume against a reference in the field of view");
    o->scene.add_to(cmd);
    cmd->add_option("--reference", o->reference, "reference projections (with a scene: a volume, or shepp-logan)")
        ->required();
    cmd->add_option("--test", o->test, "projections (with a scene: a volume) to check")->required();
    cmd->add_option("--shape", o->shape, "N_ANGLES,ROWS,COLS (required for .raw)");
    cmd->add_option("--tolerance", o->tolerance, "on the relative l2 difference (exit status 2 above it)");
    cmd->callback([o] { run_compare(*o); });
}

}  // namespace gjp::cli
