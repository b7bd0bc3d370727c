// gjp: the command-line front end of the runtime library.
//   gjp info | phantom | project | compare | validate | demo
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "gjp/cross_validation.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/image_io.h"
#include "gjp/opencl_devices.h"
#include "gjp/phantom.h"
#include "gjp/registry.h"
#include "gjp/scene.h"

namespace {

using namespace gjp;

// CPU and OpenCL run the same algorithm in float32; they differ by FMA
// contraction and fast-math reassociation only (DESIGN.md: ~4e-6 relative).
constexpr double kBackendTolerance = 1e-5;

template <size_t N, typename T>
std::array<T, N> parse_list(const std::string &text, const std::string &flag) {
    std::array<T, N> out{};
    std::vector<T> values;
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
        std::istringstream one(item);
        T v{};
        if (!(one >> v) || !(one >> std::ws).eof())
            throw Error(flag + ": '" + item + "' is not a number");
        values.push_back(v);
    }
    if (values.size() == 1 && N > 1) values.assign(N, values[0]);
    if (values.size() != N)
        throw Error(flag + " expects " + std::to_string(N) + " comma-separated values, got '" + text + "'");
    std::copy(values.begin(), values.end(), out.begin());
    return out;
}

std::string shape_text(const std::array<int64_t, 3> &s) {
    return std::to_string(s[0]) + "x" + std::to_string(s[1]) + "x" + std::to_string(s[2]);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// How a scene is given on the command line: --scene S<N>, or geometry flags.
struct SceneOptions {
    std::string scene_name, geometry_file, geometry_type, detector_shape;
    std::string volume_shape, voxel_size, volume_offset;

    void add_to(CLI::App *cmd) {
        cmd->add_option("--scene", scene_name, "benchmark scene S<N> (cone) or P<N> (parallel)");
        cmd->add_option("--geometry", geometry_file, "geometry file: 12 numbers per projection per line");
        cmd->add_option("--geometry-type", geometry_type, "cone_vec or parallel3d_vec");
        cmd->add_option("--detector-shape", detector_shape, "ROWS,COLS");
        cmd->add_option("--volume-shape", volume_shape, "NX,NY,NZ voxels");
        cmd->add_option("--voxel-size", voxel_size, "SX,SY,SZ mm (default 1)");
        cmd->add_option("--volume-offset", volume_offset, "OX,OY,OZ mm (default 0)");
    }

    Scene build() const {
        Scene scene;
        if (!scene_name.empty()) {
            if (!geometry_file.empty()) throw Error("give either --scene or --geometry, not both");
            scene = named_scene(scene_name);
        } else {
            if (geometry_file.empty()) throw Error("no scene: give --scene S<N> or --geometry FILE");
            if (geometry_type.empty()) throw Error("--geometry needs --geometry-type cone_vec|parallel3d_vec");
            if (detector_shape.empty()) throw Error("--geometry needs --detector-shape ROWS,COLS");
            if (volume_shape.empty()) throw Error("--geometry needs --volume-shape NX,NY,NZ");
            scene.name = geometry_file;
            scene.beam = parse_beam_kind(geometry_type);
            scene.views = read_geometry_file(geometry_file);
            const auto det = parse_list<2, int64_t>(detector_shape, "--detector-shape");
            scene.detector = {det[0], det[1]};
        }
        if (!volume_shape.empty()) {
            const auto shape = parse_list<3, int64_t>(volume_shape, "--volume-shape");
            if (!scene_name.empty() && shape != scene.volume.shape)
                throw Error("--volume-shape " + shape_text(shape) + " does not match scene " +
                            scene_name + " (" + shape_text(scene.volume.shape) + ")");
            scene.volume.shape = shape;
        }
        if (!voxel_size.empty()) scene.volume.spacing = parse_list<3, double>(voxel_size, "--voxel-size");
        if (!volume_offset.empty())
            scene.volume.offset = parse_list<3, double>(volume_offset, "--volume-offset");
        validate_scene(scene);
        return scene;
    }
};

// ---- gjp info ----------------------------------------------------------------
void run_info() {
    std::printf("Compiled variants:\n  %-26s %-8s %-15s %-7s %-9s %s\n", "name", "model", "geometry",
                "backend", "schedule", "target");
    for (const Variant &v : builtin_variants())
        std::printf("  %-26s %-8s %-15s %-7s %-9s %s\n", v.name.c_str(), v.model.c_str(),
                    to_string(v.beam), v.backend.c_str(), v.schedule.c_str(), v.target.c_str());
    const auto devices = opencl_devices();
    std::printf("\nOpenCL devices:%s\n", devices.empty() ? " none found" : "");
    for (const OpenClDevice &d : devices)
        std::printf("  %s: %s (%s, %s)\n", d.platform.c_str(), d.device.c_str(), d.type.c_str(),
                    d.version.c_str());
}

// ---- gjp phantom ---------------------------------------------------------------
struct PhantomOptions {
    std::string shape = "128", kind = "shepp-logan", voxel_size = "1", out;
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
    std::fprintf(stderr, "wrote %s phantom %s to %s\n", o.kind.c_str(), shape_text(grid.shape).c_str(),
                 o.out.c_str());
}

// ---- gjp project ---------------------------------------------------------------
struct ProjectOptions {
    SceneOptions scene;
    std::string volume, projector = "gjp-lin", backend, out;
};

void run_project(const ProjectOptions &o) {
    const Scene scene = o.scene.build();
    std::string backend = o.backend;
    if (backend.empty()) {
        backend = "cpu";
    } else if (backend != "cpu" && backend != "opencl") {
        throw Error("--backend must be cpu or opencl, got '" + backend + "'");
    }
    const Variant &variant = find_variant(o.projector, scene.beam, backend);
    const Volume volume = read_volume(o.volume, scene.volume.shape);
    const auto t0 = std::chrono::steady_clock::now();
    const Projections p = forward(volume, scene, variant);
    const double s = seconds_since(t0);
    write_projections(o.out, p);
    std::fprintf(stderr, "%s: %lld projections of %lldx%lld in %.3f s (%.2f ms per projection) -> %s\n",
                 variant.name.c_str(), (long long)p.n_angles, (long long)p.rows, (long long)p.cols, s,
                 1e3 * s / double(p.n_angles), o.out.c_str());
}

// ---- gjp compare -------------------------------------------------------------
struct CompareOptions {
    std::string reference, test, shape;
    double tolerance = 1e-5;
};

bool run_compare(const CompareOptions &o) {
    std::array<int64_t, 3> shape{0, 0, 0};
    if (!o.shape.empty()) shape = parse_list<3, int64_t>(o.shape, "--shape");
    const Projections ref = read_projections(o.reference, shape);
    const Projections test = read_projections(o.test, shape);
    const Agreement a = compare(ref, test, o.tolerance);
    std::printf("%s vs %s: %s\n", o.test.c_str(), o.reference.c_str(), a.summary().c_str());
    return a.pass;
}

// ---- timing and cross-validation shared by validate and demo ---------------------
struct Run {
    const Variant *variant = nullptr;
    Projections result;
    double median_s = 0.0, min_s = 0.0;
};

Run time_variant(const Variant &v, const Scene &scene, const Volume &volume, int runs) {
    ForwardProjector projector(v, scene, volume);
    projector.run();  // warm-up: OpenCL kernel build, first-touch of buffers
    std::vector<double> times;
    for (int k = 0; k < runs; k++) {
        const auto t0 = std::chrono::steady_clock::now();
        projector.run();
        times.push_back(seconds_since(t0));
    }
    std::sort(times.begin(), times.end());
    return {&v, projector.result(), times[times.size() / 2], times.front()};
}

const Run *twin_of(const std::vector<Run> &runs, const Variant &v, const std::string &backend) {
    for (const Run &r : runs)
        if (r.variant->model == v.model && r.variant->beam == v.beam && r.variant->backend == backend)
            return &r;
    return nullptr;
}

// Runs every variant on the scenes, prints the table; returns false if a
// CPU/OpenCL pair disagrees.
bool run_all_variants(const std::vector<std::pair<Scene, Volume>> &cases, int runs, std::vector<Run> *all,
                      bool with_opencl = true) {
    const bool have_opencl = with_opencl && opencl_available();
    if (with_opencl && !have_opencl)
        std::fprintf(stderr, "warning: no OpenCL device; OpenCL variants skipped\n");
    bool ok = true;
    std::printf("\n| variant | scene | backend | ms per projection (median of %d) | G ray-samples/s | agreement with CPU |\n",
                runs);
    std::printf("|---|---|---|---|---|---|\n");
    for (const auto &[scene, volume] : cases) {
        const double samples = count_ray_samples(scene);
        std::vector<Run> done;
        for (const Variant &v : builtin_variants()) {
            if (v.beam != scene.beam || (v.backend == "opencl" && !have_opencl)) continue;
            std::fprintf(stderr, "  running %s on %s ...\n", v.name.c_str(), scene.name.c_str());
            done.push_back(time_variant(v, scene, volume, runs));
        }
        for (const Run &r : done) {
            std::string agreement = "(reference)";
            if (r.variant->backend != "cpu") {
                const Run *cpu = twin_of(done, *r.variant, "cpu");
                if (cpu) {
                    const Agreement a = compare(cpu->result, r.result, kBackendTolerance);
                    agreement = a.summary();
                    ok = ok && a.pass;
                }
            }
            std::printf("| %s | %s | %s | %.3f | %.3f | %s |\n", r.variant->model.c_str(),
                        scene.name.c_str(), r.variant->backend.c_str(),
                        1e3 * r.median_s / double(scene.n_angles()), samples / r.median_s * 1e-9,
                        agreement.c_str());
        }
        if (all) all->insert(all->end(), done.begin(), done.end());
    }
    return ok;
}

// The content a benchmark scene is measured with.
Volume scene_volume(const Scene &scene, const std::string &kind) {
    std::fprintf(stderr, "rasterising %s on %s ...\n", kind.c_str(), shape_text(scene.volume.shape).c_str());
    return kind == "cylinder" ? cylinder(scene.volume) : shepp_logan(scene.volume);
}

// ---- gjp validate ---------------------------------------------------------------
struct ValidateOptions {
    std::string scene = "S64", content = "shepp-logan";
};

bool run_validate(const ValidateOptions &o) {
    if (!opencl_available()) throw Error("validate compares CPU with OpenCL variants, but no OpenCL device was found");
    Scene cone = named_scene(o.scene);
    Scene parallel = named_scene("P" + o.scene.substr(1));
    const Volume volume = scene_volume(cone, o.content);
    const bool ok = run_all_variants({{cone, volume}, {parallel, volume}}, 1, nullptr);
    std::printf("\n%s\n", ok ? "every CPU/OpenCL pair agrees" : "DISAGREEMENT between CPU and OpenCL");
    return ok;
}

// ---- gjp demo ---------------------------------------------------------------------
struct DemoOptions {
    std::string scene = "S128", out_dir = "gjp-demo", content = "shepp-logan";
    int runs = 3;
    bool cpu_only = false;
};

bool run_demo(const DemoOptions &o) {
    const Scene cone = named_scene(o.scene);
    const Scene parallel = named_scene("P" + o.scene.substr(1));
    const Volume phantom = scene_volume(cone, o.content);
    std::vector<Run> runs;
    const bool ok = run_all_variants({{cone, phantom}, {parallel, phantom}}, o.runs, &runs, !o.cpu_only);

    std::filesystem::create_directories(o.out_dir);
    for (const Run &r : runs) {
        if (r.variant->backend != "cpu") continue;
        const std::string base = o.out_dir + "/" + r.variant->name;
        write_projections(base + ".tif", r.result);
        const Projections &p = r.result;
        for (int64_t angle : {int64_t(0), p.n_angles / 4}) {
            const std::string png = base + "_angle" + std::to_string(angle) + ".png";
            write_png(png, &p.data[size_t(angle * p.rows * p.cols)], p.rows, p.cols);
        }
    }
    std::printf("\nprojection stacks (TIFF) and images (PNG) in %s/\n%s\n", o.out_dir.c_str(),
                ok ? "every CPU/OpenCL pair agrees" : "DISAGREEMENT between CPU and OpenCL");
    return ok;
}

}  // namespace

int main(int argc, char **argv) {
    CLI::App app{"gjp: Generalized Joseph Projector (Dittmann 2016) compiled with Halide"};
    app.require_subcommand(1);

    app.add_subcommand("info", "list the compiled variants and the OpenCL devices");

    PhantomOptions phantom;
    auto *ph = app.add_subcommand("phantom", "rasterise a test volume");
    ph->add_option("--shape", phantom.shape, "N or NX,NY,NZ")->required();
    ph->add_option("--kind", phantom.kind, "shepp-logan or cylinder");
    ph->add_option("--supersample", phantom.supersample, "K: K^3 samples per voxel");
    ph->add_option("--voxel-size", phantom.voxel_size, "SX,SY,SZ mm");
    ph->add_option("--out", phantom.out, "output file (.raw, .tif, .exr)")->required();

    ProjectOptions project;
    auto *pr = app.add_subcommand("project", "forward-project a volume");
    project.scene.add_to(pr);
    pr->add_option("--volume", project.volume, "volume file (.raw, .tif, .exr)")->required();
    pr->add_option("--projector", project.projector, "gjp-lin or gjp-spl");
    pr->add_option("--backend", project.backend, "cpu or opencl (default cpu)");
    pr->add_option("--out", project.out, "projection file (.raw, .tif, .exr)")->required();

    ValidateOptions validate;
    auto *va = app.add_subcommand("validate", "every CPU variant against its OpenCL twin");
    va->add_option("--scene", validate.scene, "S<N>");
    va->add_option("--content", validate.content, "shepp-logan or cylinder");

    CompareOptions cmp;
    auto *co = app.add_subcommand("compare", "relative l2 and max abs difference of two projection files");
    co->add_option("--reference", cmp.reference, "reference projections")->required();
    co->add_option("--test", cmp.test, "projections to check")->required();
    co->add_option("--shape", cmp.shape, "N_ANGLES,ROWS,COLS (required for .raw)");
    co->add_option("--tolerance", cmp.tolerance, "on the relative l2 difference");

    DemoOptions demo;
    auto *de = app.add_subcommand("demo", "the main job: every variant on S128 with the phantom");
    de->add_option("--scene", demo.scene, "S<N>");
    de->add_option("--runs", demo.runs, "timed runs per variant (after one warm-up)");
    de->add_option("--out-dir", demo.out_dir, "where images and stacks go");
    de->add_option("--content", demo.content, "shepp-logan or cylinder");
    de->add_flag("--cpu-only", demo.cpu_only, "skip the OpenCL variants");

    CLI11_PARSE(app, argc, argv);
    try {
        if (app.got_subcommand("info")) run_info();
        if (app.got_subcommand("phantom")) run_phantom(phantom);
        if (app.got_subcommand("project")) run_project(project);
        if (app.got_subcommand("validate") && !run_validate(validate)) return 2;
        if (app.got_subcommand("compare") && !run_compare(cmp)) return 2;
        if (app.got_subcommand("demo") && !run_demo(demo)) return 2;
    } catch (const gjp::Error &e) {
        std::fprintf(stderr, "gjp: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
