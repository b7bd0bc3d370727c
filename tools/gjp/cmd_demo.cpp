// gjp validate: every CPU variant against its OpenCL twin.
// gjp demo: the main job: the runtime's picks on S128 with the phantom (--all: every variant).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/image_io.h"
#include "gjp/opencl_devices.h"
#include "gjp/phantom.h"
#include "gjp/registry.h"
#include "gjp/scene_analysis.h"

namespace gjp::cli {

namespace {

// Every variant of a model computes the same sums in float32; they differ by
// FMA contraction, fast-math reassociation and (column-shared form) the order
// of the in-plane and z interpolation only (measured ~5e-7 relative).
constexpr double kBackendTolerance = 1e-5;

struct Run {
    const Variant *variant = nullptr;
    Projections result;
    double median_s = 0.0, min_s = 0.0;
};

Run time_variant(const Variant &v, const Scene &scene, const Volume &volume, int runs) {
    ForwardProjector projector(v, scene, volume);
    projector.run();  // warm-up: OpenCL kernel build and upload, first touch of buffers
    std::vector<double> times;
    for (int k = 0; k < std::max(runs, 1); k++) {
        const auto t0 = std::chrono::steady_clock::now();
        projector.run();
        times.push_back(seconds_since(t0));
    }
    std::sort(times.begin(), times.end());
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

// Which variants a run takes: every one that fits the scene, or the quick
// demo's: per model the runtime's pick on the CPU and the generic CPU variant
// it is checked against, and gjp-lin's OpenCL pick as the cross-backend
// check (OpenCL on a CPU, through PoCL, is slow: pencil-2x2 alone took 48 s of
// the full demo's 210 on the 2-core Xeon VM).
enum class Selection { every_variant, the_picks };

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

// Runs the selected variants that fit each scene, prints one table; returns
// false if a variant disagrees with its generic CPU twin.
bool run_all_variants(const std::vector<std::pair<Scene, Volume>> &cases, int runs, bool with_opencl,
                      const std::string &only, std::vector<Run> *all, Selection selection = Selection::every_variant) {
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

// The cone-beam benchmark scene and its parallel-beam twin.
std::vector<Scene> scene_pair(const std::string &name) {
    const Scene cone = named_scene(name);
    if (cone.beam != BeamKind::cone) throw Error("--scene must be a cone-beam scene S<N>, got '" + name + "'");
    return {cone, named_scene("P" + name.substr(1))};
}

struct Options {
    std::string scene, content = "shepp-logan", out_dir = "gjp-demo";
    int runs = 3;
    int views = 0;  // evenly spaced views of the scene's 360 (0: all)
    bool cpu_only = false, all = false;
    std::string only;
};

void run_validate(const Options &o) {
    if (!opencl_available()) throw Error("validate compares CPU with OpenCL variants, but no OpenCL device was found");
    const std::vector<Scene> scenes = scene_pair(o.scene);
    const Volume volume = scene_volume(scenes[0], o.content);
    const bool ok = run_all_variants({{scenes[0], volume}, {scenes[1], volume}}, 1, true, o.only, nullptr);
    std::printf("\n%s\n", ok ? "every variant agrees with its generic CPU twin" : "DISAGREEMENT between variants");
    if (!ok) exit_status = 2;
}

void run_demo(const Options &o) {
    std::vector<Scene> scenes = scene_pair(o.scene);
    for (Scene &s : scenes) s = view_subset(s, o.views);
    const Volume volume = scene_volume(scenes[0], o.content);
    std::vector<Run> runs;
    const bool ok = run_all_variants({{scenes[0], volume}, {scenes[1], volume}}, o.runs, !o.cpu_only, o.only, &runs,
                                     o.all ? Selection::every_variant : Selection::the_picks);

    std::filesystem::create_directories(o.out_dir);
    for (const Run &r : runs) {
        if (r.variant->backend != Backend::cpu) continue;
        const std::string base = o.out_dir + "/" + r.variant->name;
        write_projections(base + ".tif", r.result);
        const Projections &p = r.result;
        for (int64_t angle : {int64_t(0), p.n_angles / 4}) {
            const std::string png = base + "_angle" + std::to_string(angle) + ".png";
            write_png(png, &p.data[size_t(angle * p.rows * p.cols)], p.rows, p.cols);
        }
    }
    std::printf("\nprojection stacks (TIFF) and images (PNG) of the CPU variants in %s/\n%s\n", o.out_dir.c_str(),
                o.cpu_only ? ""
                : ok       ? "every variant agrees with its generic CPU twin"
                           : "DISAGREEMENT between variants");
    if (!ok) exit_status = 2;
}

}  // namespace

void register_validate_and_demo(CLI::App &app) {
    auto v = std::make_shared<Options>();
    v->scene = "S64";
    auto *va = app.add_subcommand("validate", "every CPU variant against its OpenCL twin");
    va->add_option("--scene", v->scene, "S<N> (its parallel twin P<N> runs too)");
    va->add_option("--content", v->content, "shepp-logan or cylinder");
    va->callback([v] { run_validate(*v); });

    auto d = std::make_shared<Options>();
    d->scene = "S128";
    d->views = 36;  // --views 0 for all 360
    auto *de = app.add_subcommand(
        "demo", "the main job: the runtime's pick per model on S128 (and P128) with the phantom, checked");
    de->add_option("--views", d->views, "evenly spaced views of the 360 (default 36; 0: all)");
    de->add_option("--scene", d->scene, "S<N>");
    de->add_option("--runs", d->runs, "timed runs per variant, after one warm-up");
    de->add_option("--content", d->content, "shepp-logan or cylinder");
    de->add_option("--out-dir", d->out_dir, "where images and stacks go");
    de->add_flag("--cpu-only", d->cpu_only, "skip the OpenCL variants");
    de->add_flag("--all", d->all, "every variant on every backend, not only the picks (minutes)");
    de->add_option("--only", d->only, "run only the variants whose name contains this");
    de->callback([d] { run_demo(*d); });
}

}  // namespace gjp::cli
