// gjp_reference_project: the double-precision Algorithm 1 of tests/reference
// as a command, so that `gjp project` output can be checked against it:
//   gjp_reference_project --scene S128 --volume phantom.tif --model gjp-lin --out ref.tif
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>

#include "algorithm1.h"
#include "gjp/error.h"
#include "gjp/image_io.h"
#include "gjp/registry.h"
#include "gjp/scene.h"

int main(int argc, char **argv) {
    CLI::App app{"double-precision reference of GJP Algorithm 1 (independent of Halide)"};
    std::string scene_name, volume_path, model = "gjp-lin", out;
    app.add_option("--scene", scene_name, "S<N> or P<N>")->required();
    app.add_option("--volume", volume_path, "volume file")->required();
    app.add_option("--model", model, "gjp-lin or gjp-spl");
    app.add_option("--out", out, "projection file")->required();
    CLI11_PARSE(app, argc, argv);
    try {
        const gjp::Scene scene = gjp::named_scene(scene_name);
        const gjp::Volume volume = gjp::read_volume(volume_path, scene.volume.shape);
        const auto t0 = std::chrono::steady_clock::now();
        const gjp::Projections p = gjp::reference_forward(volume, scene, gjp::parse_kind<gjp::Model>(model));
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        gjp::write_projections(out, p);
        std::fprintf(stderr, "reference %s on %s: %.1f s -> %s\n", model.c_str(), scene_name.c_str(), s, out.c_str());
    } catch (const std::exception &e) {
        std::fprintf(stderr, "gjp_reference_project: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
