#include "variant_runs.h"

#include <cstdio>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/opencl_devices.h"
#include "gjp/phantom.h"
#include "gjp/scene_analysis.h"

namespace gjp::cli {

namespace {

// Every variant of a model computes the same sums in float32; they differ by
// FMA contraction, fast-math reassociation and (column-shared form) the order
// of the in-plane and z interpolation only (measured ~5e-7 relative).
constexpr double kBackendTolerance = 1e-5;

Run time_variant(const Variant &v, const Scene &scene, const Volume &volume, int runs) {
    ForwardProjector projector(v, scene, volume);
    // (The warm-up: OpenCL kernel build and upload, first touch of buffers.)
    const std::vector<double> times = time_runs([&] { projector.run(); }, runs, WarmUp::first);
    return {&v, projector.result(), times[times.size() / 2], times.front()};
}

// The generic CPU variant of the same model: what every other variant of the
// model is checked against.
const Run *generic_cpu_twin(const std::vector<Run> &runs, const Variant &v) {
    for (const Run &r : runs)
        if (r.variant->model == v.model && r.variant->beam == v.beam && r.variant->backend == Backend::cpu &&
            r.variant->form == Form::generic)
            return &r;
    return nullptr;
}

// The quick demo's variants for a scene (each pick analyses the scene once:
// chosen once per scene, not per variant).
std::set<const Variant *> quick_demo_variants(const Scene &scene, bool have_opencl) {
    std::set<const Variant *> picks;
    for (const Model model : model_names()) {
        try {
            picks.insert(&find_variant({model, scene.beam}));
            picks.insert(&find_variant({model, scene}));
            if (have_opencl && model == Model::gjp_lin) picks.insert(&find_variant({model, scene, Backend::opencl}));
        } catch (const Error &) {  // no variant of this model for the scene's beam kind or backend
        }
    }
    return picks;
}

}  // namespace

bool run_all_variants(const std::vector<std::pair<Scene, Volume>> &cases, int runs, bool with_opencl,
                      const std::string &only, std::vector<Run> *all, Selection selection) {
    const bool have_opencl = with_opencl && opencl_available();
    if (with_opencl && !have_opencl) std::fprintf(stderr, "warning: no OpenCL device; OpenCL variants skipped\n");
    bool ok = true;
    std::vector<std::string> lines;
    for (const auto &[scene, volume] : cases) {
        const double samples = count_ray_samples(scene);
        const SceneTraits traits = analyse_scene(scene);
        const std::set<const Variant *> picks =
            selection == Selection::the_picks ? quick_demo_variants(scene, have_opencl) : std::set<const Variant *>{};
        std::vector<Run> done;
        for (const Variant &v : builtin_variants()) {
            if (v.beam != scene.beam || (v.backend == Backend::opencl && !have_opencl)) continue;
            if (!variant_can_run(v, traits)) continue;
            if (!only.empty() && v.name.find(only) == std::string::npos) continue;
            if (selection == Selection::the_picks && !picks.count(&v)) continue;
            std::fprintf(stderr, "  %s on %s: warm-up and %d timed runs ...\n", v.name.c_str(), scene.name.c_str(),
                         runs);
            done.push_back(time_variant(v, scene, volume, runs));
        }
        for (const Run &r : done) {
            std::string agreement = "(the reference of its model)";
            const Run *cpu = generic_cpu_twin(done, *r.variant);
            if (cpu != &r) {
                agreement = "no generic CPU twin";
                if (cpu) {
                    const Agreement a = compare(cpu->result, r.result, kBackendTolerance);
                    agreement = a.summary();
                    ok = ok && a.pass;
                }
            }
            char line[512];
            std::snprintf(line, sizeof line, "| %s | %s | %s | %s | %.3f | %.3f | %s |", r.variant->name.c_str(),
                          scene.name.c_str(), to_string(r.variant->backend).c_str(), to_string(r.variant->form).c_str(),
                          1e3 * r.median_s / double(scene.n_angles()), samples / r.median_s * 1e-9, agreement.c_str());
            lines.push_back(line);
        }
        if (all) all->insert(all->end(), done.begin(), done.end());
    }
    std::printf(
        "\n| variant | scene | backend | form | ms per projection (median of %d) | G ray-samples/s | "
        "agreement with the generic CPU variant |\n|---|---|---|---|---|---|---|\n",
        runs);
    for (const std::string &l : lines) std::printf("%s\n", l.c_str());
    return ok;
}

Volume scene_volume(const Scene &scene, const std::string &content) {
    std::fprintf(stderr, "rasterising %s on %s ...\n", content.c_str(), shape_text(scene.volume.shape).c_str());
    if (content == "cylinder") return cylinder(scene.volume);
    if (content == "shepp-logan") return shepp_logan(scene.volume);
    throw Error("--content must be shepp-logan or cylinder, got '" + content + "'");
}

std::vector<Scene> scene_pair(const std::string &name) {
    const Scene cone = named_scene(name);
    if (cone.beam != BeamKind::cone) throw Error("--scene must be a cone-beam scene S<N>, got '" + name + "'");
    return {cone, named_scene("P" + name.substr(1))};
}

}  // namespace gjp::cli
