// gjp validate: every CPU variant against its OpenCL twin, on S<N> and P<N>.
#include <cstdio>
#include <memory>

#include "cli.h"
#include "gjp/opencl_devices.h"
#include "variant_runs.h"

namespace gjp::cli {

namespace {

struct ValidateOptions {
    std::string scene, content = "shepp-logan", only;
};

void run_validate(const ValidateOptions &o) {
    if (!opencl_available()) throw Error("validate compares CPU with OpenCL variants, but no OpenCL device was found");
    const std::vector<Scene> scenes = scene_pair(o.scene);
    const Volume volume = scene_volume(scenes[0], o.content);
    const bool ok = run_all_variants({{scenes[0], volume}, {scenes[1], volume}}, 1, true, o.only, nullptr);
    std::printf("\n%s\n", ok ? "every variant agrees with its generic CPU twin" : "DISAGREEMENT between variants");
    if (!ok) exit_status = 2;
}

}  // namespace

void register_validate(CLI::App &app) {
    auto v = std::make_shared<ValidateOptions>();
    v->scene = "S64";
    auto *va = app.add_subcommand("validate", "every CPU variant against its OpenCL twin");
    va->add_option("--scene", v->scene, "S<N> (its parallel twin P<N> runs too)");
    va->add_option("--content", v->content, "shepp-logan or cylinder");
    va->callback([v] { run_validate(*v); });
}

}  // namespace gjp::cli
