// gjp bench: error against run time (Dittmann 2016's Table 1 and Fig. 7 as one
// report). Every forward variant on every backend, the plain C++ loop of
// Algorithm 1 and, where installed, RTK's Joseph filter, on one scene with the
// Shepp-Logan phantom: time per projection, throughput, memory access rate
// and relative l2 error against the analytic projections. Tables (Markdown,
// CSV, JSON) and plots (error against time with the Pareto front, error
// against angle) in --out-dir. --scaling: time against the volume size N.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_inputs.h"
#include "bench_rows.h"
#include "bench_rtk.h"
#include "cli.h"
#include "gjp/analytic.h"
#include "gjp/backward.h"
#include "gjp/forward.h"
#include "gjp/image_io.h"
#include "gjp/opencl_devices.h"
#include "gjp/phantom.h"
#include "gjp/registry.h"
#include "gjp/scene_analysis.h"
#include "gjp/voxel_driven.h"
#include "hand_simd.h"
#include "machine.h"
#include "memory_limit.h"
#include "plain_loop.h"

namespace gjp::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace bench;

struct BenchOptions {
    SceneOptions scene;
    std::string views = "36", out_dir = "gjp-bench", only, rtk_python, scaling;
    int runs = 5, rtk_threads = 2, rounds = 1;
    bool cpu_only = false, no_rtk = false, scaling_opencl = false, no_backward = false;
};

std::string opencl_device_summary() {
    const std::optional<OpenClDevice> &d = opencl_pipeline_device();
    if (!d) return "none";
    return d->platform.find("Portable") != std::string::npos ? "PoCL" : d->platform + ": " + d->device;
}

// --views: "all" (0) or a count of at least 1.
int view_count(const std::string &views) {
    if (views == "all") return 0;
    try {
        size_t used = 0;
        const int want = std::stoi(views, &used);
        if (used == views.size() && want >= 1) return want;
    } catch (const std::exception &) {
    }
    throw Error("--views: expected a count of at least 1 or 'all', got '" + views + "'");
}

// ---- the report -------------------------------------------------------------

// --only: comma-separated parts of names, any of which selects a row.
bool wanted(const BenchOptions &o, const std::string &name) {
    return o.only.empty() || contains_one_of(name, o.only);
}

void run_report(const BenchOptions &o) {
    BenchOptions opt = o;
    if (opt.scene.scene_name.empty() && opt.scene.geometry_file.empty()) opt.scene.scene_name = "S256";
    const Scene full = opt.scene.build();
    const int views = view_count(opt.views);
    const std::vector<int64_t> keep = evenly_spaced_views(full.n_angles(), views);
    const Scene scene = view_subset(full, views);
    fs::create_directories(opt.out_dir);
    const bool have_opencl = !opt.cpu_only && opencl_available();
    const std::string views_note = keep.size() == size_t(full.n_angles())
                                       ? "all " + std::to_string(full.n_angles()) + " views"
                                       : std::to_string(keep.size()) + " of the " + std::to_string(full.n_angles()) +
                                             " views, evenly spaced (every " +
                                             std::to_string(full.n_angles() / int64_t(keep.size())) +
                                             "th; --views all for all)";
    std::fprintf(stderr, "gjp bench: %s, %s, warm-up + %d runs each\n", full.name.c_str(), views_note.c_str(),
                 opt.runs);

    const Volume volume = cached_phantom(scene, opt.out_dir);
    const Projections truth = cached_analytic(scene, opt.out_dir);
    const double samples = count_ray_samples(scene);
    const SceneTraits traits = analyse_scene(scene);

    // The memory's bandwidth before and after the runs: on a shared VM it
    // moves within minutes, and the memory-bound rows with it.
    const double triad_before = memory_triad_gb_per_s();
    std::vector<Row> rows;
    std::vector<std::string> skipped;
    for (const Variant &v : builtin_variants()) {
        if (v.beam != scene.beam || !variant_can_run(v, traits) || !wanted(opt, v.name)) continue;
        if ((v.backend == Backend::opencl && !have_opencl) || (v.backend != Backend::cpu && opt.cpu_only)) continue;
        std::fprintf(stderr, "  %-34s warm-up + %d runs ...", v.name.c_str(), opt.runs);
        Row r;
        r.name = v.name;
        r.implementation = "halide";
        r.model = to_string(v.model);
        r.backend = v.backend == Backend::opencl ? "opencl (" + opencl_device_summary() + ")" : to_string(v.backend);
        r.form = to_string(v.form);
        r.target = v.target;
        try {  // a device that fails (e.g. no CUDA driver) skips its rows, not the report
            ForwardProjector p(v, scene, volume);
            fill_speed(r, time_runs([&] { p.run(); }, opt.runs, WarmUp::first), scene.n_angles(), samples);
            fill_error(r, truth, p.result());
        } catch (const Error &e) {
            std::fprintf(stderr, " skipped: %s\n", e.what());
            skipped.push_back(v.name + " (" + e.what() + ")");
            continue;
        }
        std::fprintf(stderr, " %.2f ms per projection, error %.5f\n", r.ms_median, r.rel_l2);
        rows.push_back(r);
    }
    for (const std::string model : {"gjp-lin", "gjp-spl"}) {
        const std::string name = "plain_loop_" + std::string(model == "gjp-lin" ? "gjp_lin" : "gjp_spl");
        if (!wanted(opt, name)) continue;
        std::fprintf(stderr, "  %-34s warm-up + %d runs ...", name.c_str(), opt.runs);
        PlainLoopProjector p(volume, scene, model);
        Row r;
        r.name = name;
        r.implementation = "plain C++ loop";
        r.model = model;
        r.backend = "cpu";
        r.form = "one ray at a time, OpenMP";
        r.target = "g++ -O3 -march=x86-64-v3";
        fill_speed(r, time_runs([&] { p.run(); }, opt.runs, WarmUp::first), scene.n_angles(), samples);
        fill_error(r, truth, p.result());
        std::fprintf(stderr, " %.2f ms per projection, error %.5f\n", r.ms_median, r.rel_l2);
        rows.push_back(r);
    }
    // The hand-written SIMD kernel of the column-shared case (hand_simd.h):
    // it refuses other scenes and instruction sets this CPU does not run.
    for (const std::string isa : {"avx2", "avx512"}) {
        const std::string name = "hand_simd_gjp_lin_" + isa;
        if (!wanted(opt, name)) continue;
        std::fprintf(stderr, "  %-34s warm-up + %d runs ...", name.c_str(), opt.runs);
        Row r;
        r.name = name;
        r.implementation = "hand-written SIMD";
        r.model = "gjp-lin";
        r.backend = "cpu";
        r.form = "column-shared, OpenMP";
        r.target = isa + " intrinsics, run-time dispatch";
        try {
            HandSimdProjector p(volume, scene, isa);
            fill_speed(r, time_runs([&] { p.run(); }, opt.runs, WarmUp::first), scene.n_angles(), samples);
            fill_error(r, truth, p.result());
        } catch (const Error &e) {
            std::fprintf(stderr, " skipped: %s\n", e.what());
            skipped.push_back(name + " (" + e.what() + ")");
            continue;
        }
        std::fprintf(stderr, " %.2f ms per projection, error %.5f\n", r.ms_median, r.rel_l2);
        rows.push_back(r);
    }
    std::string rtk_note;
    if (opt.no_rtk) {
        rtk_note = "RTK: not run (--no-rtk)";
    } else if (wanted(opt, "rtk_joseph")) {
        std::fprintf(stderr, "  %-34s warm-up + %d runs (tools/rtk_joseph.py) ...", "rtk_joseph", opt.runs);
        Row r;
        Projections p;
        std::string why;
        if (run_rtk({opt.rtk_python, opt.rtk_threads, opt.runs}, scene, volume, opt.out_dir, r, p, why)) {
            fill_error(r, truth, p);
            std::fprintf(stderr, " %.2f ms per projection, error %.5f\n", r.ms_median, r.rel_l2);
            rows.push_back(r);
            rtk_note = "RTK: " + r.implementation + ", " + r.backend;
        } else {
            std::fprintf(stderr, " absent\n");
            rtk_note = "RTK: absent (" + why + ")";
        }
    }
    // Backprojection: every backprojector of the scene's beam on the analytic
    // projections; throughput in voxel updates (voxels x views) per second.
    struct BackRow {
        std::string name, model, backend;
        double ms_median = 0, ms_min = 0, gups = 0;
    };
    std::vector<BackRow> back_rows;
    if (!opt.no_backward) {
        const double updates = double(scene.volume.voxels()) * double(scene.n_angles());
        for (const Variant &v : builtin_variants(Direction::backward)) {
            if (v.beam != scene.beam || !variant_can_run(v, traits) || !wanted(opt, v.name)) continue;
            if ((v.backend == Backend::opencl && !have_opencl) || (v.backend != Backend::cpu && opt.cpu_only)) continue;
            std::fprintf(stderr, "  %-34s warm-up + %d runs ...", v.name.c_str(), opt.runs);
            BackRow b{v.name, to_string(v.model),
                      v.backend == Backend::opencl ? "opencl (" + opencl_device_summary() + ")" : to_string(v.backend)};
            try {
                std::vector<double> t;
                if (v.model == Model::voxel_driven) {
                    VoxelDrivenBackprojector bp(v, scene, truth);
                    t = time_runs([&] { bp.run(); }, opt.runs, WarmUp::first);
                } else {
                    BackProjector bp(v, scene, truth);
                    t = time_runs([&] { bp.run(); }, opt.runs, WarmUp::first);
                }
                b.ms_median = 1e3 * t[t.size() / 2] / double(scene.n_angles());
                b.ms_min = 1e3 * t.front() / double(scene.n_angles());
                b.gups = updates / t[t.size() / 2] * 1e-9;
            } catch (const Error &e) {
                std::fprintf(stderr, " skipped: %s\n", e.what());
                skipped.push_back(v.name + " (" + e.what() + ")");
                continue;
            }
            std::fprintf(stderr, " %.2f ms per projection, %.3f GUPS\n", b.ms_median, b.gups);
            back_rows.push_back(b);
        }
    }
    if (rows.empty() && back_rows.empty()) throw Error("nothing to benchmark (check --only)");

    // ---- report ----
    const double triad_after = memory_triad_gb_per_s();
    std::string header =
        "gjp bench: " + full.name + ", " + shape_text(scene.volume.shape) + " volume, " +
        std::to_string(scene.detector.rows) + "x" + std::to_string(scene.detector.cols) + " detector, " + views_note +
        "; Shepp-Logan phantom (5^3 samples per voxel), error against analytic line integrals " +
        "(8x8 rays per pixel) over the timed views; warm-up then " + std::to_string(opt.runs) + " runs; " +
        cpu_model_name() + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads" +
        ", memory bandwidth " + fmt("%.1f", triad_before) + " GB/s before the runs and " + fmt("%.1f", triad_after) +
        " after (triad, one slice per thread)" +
        (have_opencl ? ""
                     : "; OpenCL not run (" + std::string(opt.cpu_only ? "--cpu-only" : "no OpenCL device") + ")") +
        "; " + rtk_note + ". Memory access: 4 voxel reads x 4 bytes per ray-sample.\n";
    for (const std::string &s : skipped) header += "Skipped: " + s + "\n";
    // (--only may pick backprojectors alone.)
    std::string table = rows.empty() ? std::string() : markdown(rows);
    if (!back_rows.empty()) {
        table +=
            "\nBackprojection (matched transposes and the voxel-driven gather) of the analytic projections; "
            "GUPS = voxels x views / s / 1e9:\n\n| backprojector | model | backend | ms/projection (median) | "
            "ms/projection (min) | GUPS |\n|---|---|---|---|---|---|\n";
        for (const BackRow &b : back_rows)
            table += "| " + b.name + " | " + b.model + " | " + b.backend + " | " + fmt("%.2f", b.ms_median) + " | " +
                     fmt("%.2f", b.ms_min) + " | " + fmt("%.3f", b.gups) + " |\n";
    }
    std::printf("\n%s\n%s", header.c_str(), table.c_str());
    write_text_file(opt.out_dir + "/bench.md", header + "\n" + table);
    write_text_file(opt.out_dir + "/bench.csv", csv(rows));
    json j = {{"scene", full.name},
              {"volume_shape", scene.volume.shape},
              {"detector", {scene.detector.rows, scene.detector.cols}},
              {"views_timed", keep},
              {"views_total", full.n_angles()},
              {"runs", opt.runs},
              {"cpu", cpu_model_name()},
              {"hardware_threads", std::thread::hardware_concurrency()},
              {"memory_triad_gb_per_s_before_runs", triad_before},
              {"memory_triad_gb_per_s_after_runs", triad_after},
              {"ray_samples_per_run", samples},
              {"notes", header},
              {"rows", json::array()}};
    for (const Row &r : rows) j["rows"].push_back(row_json(r));
    j["backprojection"] = json::array();
    for (const BackRow &b : back_rows)
        j["backprojection"].push_back({{"name", b.name},
                                       {"model", b.model},
                                       {"backend", b.backend},
                                       {"ms_per_projection_median", b.ms_median},
                                       {"ms_per_projection_min", b.ms_min},
                                       {"gups", b.gups}});
    write_text_file(opt.out_dir + "/bench.json", j.dump(2) + "\n");

    // Error against angle, one line per model (its generic CPU variant), and RTK.
    std::string ecsv = "index,angle_deg";
    std::vector<const Row *> lines;
    for (const Row &r : rows)
        if ((r.implementation == "halide" && r.backend == "cpu" && r.form == "generic") || r.name == "rtk_joseph")
            lines.push_back(&r), ecsv += "," + (r.name == "rtk_joseph" ? std::string("RTK Joseph") : r.model);
    ecsv += "\n";
    const bool named = is_scene_name(full.name);
    for (size_t k = 0; k < keep.size(); k++) {
        ecsv += std::to_string(keep[k]) + "," +
                (named ? fmt("%.3f", 360.0 * double(keep[k]) / double(full.n_angles())) : "");
        for (const Row *r : lines) ecsv += "," + fmt("%.9e", r->per_projection[k]);
        ecsv += "\n";
    }
    write_text_file(opt.out_dir + "/error_vs_angle.csv", ecsv);
    const std::string pareto = opt.out_dir + "/error_vs_time.png", angle = opt.out_dir + "/error_vs_angle.png";
    if (!rows.empty() && run_plot_script("plot_bench.py", {"pareto", opt.out_dir + "/bench.json", pareto}) &&
        (lines.empty() ||
         run_plot_script("plot_error_vs_angle.py", {opt.out_dir + "/error_vs_angle.csv", angle,
                                                    "relative l2 error against analytic, " + full.name})))
        std::fprintf(stderr, "wrote %s and %s\n", pareto.c_str(), angle.c_str());
    std::fprintf(stderr, "wrote bench.md, bench.csv, bench.json, error_vs_angle.csv in %s\n", opt.out_dir.c_str());
}

// ---- scaling ------------------------------------------------------------------

// The median as time_runs and fill_speed take it (the upper one of an even count).
double median_of(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

void run_scaling(const BenchOptions &o) {
    std::vector<int64_t> sizes;
    {
        std::stringstream in(o.scaling);
        std::string item;
        while (std::getline(in, item, ',')) {
            try {
                sizes.push_back(std::stoll(item));
            } catch (const std::exception &) {
                throw Error("--scaling: '" + item + "' is not a size N");
            }
        }
    }
    if (sizes.empty()) throw Error("--scaling needs sizes, e.g. 64,128,256,512");
    fs::create_directories(o.out_dir);
    const bool have_opencl = o.scaling_opencl && opencl_available();
    // Each round times every size once, in turn: the sizes' figures come from
    // the same stretch of the machine's time, not one size per stretch (on a
    // shared VM the speed drifts within minutes).
    struct Point {
        std::vector<double> ms_median, ms_min, gsamples;  // one per round
    };
    std::map<std::pair<std::string, int64_t>, Point> points;
    std::vector<std::string> order;  // the series, in the order first timed
    const double triad_before = memory_triad_gb_per_s();
    for (int round = 1; round <= o.rounds; round++) {
        for (int64_t n : sizes) {
            const Scene full = named_scene("S" + std::to_string(n));
            const Scene scene = view_subset(full, view_count(o.views));
            std::fprintf(stderr, "S%lld: solid cylinder, %lld views (round %d of %d) ...\n", (long long)n,
                         (long long)scene.n_angles(), round, o.rounds);
            const Volume volume = cylinder(scene.volume, 1);  // the work does not depend on the content
            const double samples = count_ray_samples(scene);
            const SceneTraits traits = analyse_scene(scene);
            auto record = [&](const std::string &name, const std::string &model, const std::function<void()> &run) {
                std::fprintf(stderr, "  %-28s S%lld ...", name.c_str(), (long long)n);
                Row r;
                r.model = model;
                fill_speed(r, time_runs(run, o.runs, WarmUp::first), scene.n_angles(), samples);
                std::fprintf(stderr, " %.2f ms per projection, %.3f G ray-samples/s\n", r.ms_median, r.gsamples_per_s);
                if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
                Point &pt = points[{name, n}];
                pt.ms_median.push_back(r.ms_median);
                pt.ms_min.push_back(r.ms_min);
                pt.gsamples.push_back(r.gsamples_per_s);
            };
            for (const Variant &v : builtin_variants()) {
                if (v.beam != scene.beam || !variant_can_run(v, traits) || !wanted(o, v.name)) continue;
                if (v.backend == Backend::opencl && !have_opencl) continue;
                if (fits_one_call(scene, v)) {
                    ForwardProjector p(v, scene, volume);
                    record(v.name, to_string(v.model), [&] { p.run(); });
                    continue;
                }
                // Past 2 GiB per buffer (S1024 and up): z-slabs, as gjp project
                // runs it, within the default --memory-limit beside the volume and the stack.
                if (v.backend != Backend::cpu) continue;
                // The slabs are copied into the pipeline layout once, as
                // ForwardProjector copies a volume of one call: the runs time
                // the pipelines (and the row bands' sums).
                std::vector<float> stack(size_t(scene.n_angles() * scene.detector.rows * scene.detector.cols));
                SlabSettings slabs;
                slabs.memory_bytes = MemoryLimitOption{}.bytes() - 4.0 * double(volume.data.size() + stack.size());
                SlabbedForwardProjector p(v, scene, volume.data.data(), slabs);
                record(v.name + " (" + std::to_string(p.slab_count()) + " z-slabs)", to_string(v.model),
                       [&] { p.run(stack.data()); });
            }
            if (wanted(o, "plain_loop_gjp_lin")) {
                PlainLoopProjector p(volume, scene, "gjp-lin");
                record("plain_loop_gjp_lin", "gjp-lin", [&] { p.run(); });
            }
            for (const std::string isa : {"avx2", "avx512"}) {
                const std::string name = "hand_simd_gjp_lin_" + isa;
                if (!wanted(o, name)) continue;
                try {
                    HandSimdProjector p(volume, scene, isa);
                    record(name, "gjp-lin", [&] { p.run(); });
                } catch (const Error &e) {
                    std::fprintf(stderr, "  %-28s S%lld skipped: %s\n", name.c_str(), (long long)n, e.what());
                }
            }
        }
    }
    // Per series and size: the median over the rounds (of each round's median).
    const double triad_after = memory_triad_gb_per_s();
    json j = {{"cpu", cpu_model_name()},
              {"memory_triad_gb_per_s_before_runs", triad_before},
              {"memory_triad_gb_per_s_after_runs", triad_after},
              {"runs", o.runs},
              {"rounds", o.rounds},
              {"views", o.views},
              {"series", json::object()}};
    std::string table = o.rounds > 1
                            ? "| variant | N | ms/projection (median of the rounds) | rounds' medians, min-max | "
                              "G ray-samples/s |\n|---|---|---|---|---|\n"
                            : "| variant | N | ms/projection (median) | G ray-samples/s |\n|---|---|---|---|\n";
    for (const std::string &name : order)
        for (int64_t n : sizes) {
            const auto it = points.find({name, n});
            if (it == points.end()) continue;
            const Point &pt = it->second;
            const double ms = median_of(pt.ms_median), rate = median_of(pt.gsamples);
            const auto [lo, hi] = std::minmax_element(pt.ms_median.begin(), pt.ms_median.end());
            j["series"][name].push_back(
                {{"n", n},
                 {"ms_per_projection_median", ms},
                 {"ms_per_projection_min", *std::min_element(pt.ms_min.begin(), pt.ms_min.end())},
                 {"ms_per_projection_round_medians", pt.ms_median},
                 {"g_ray_samples_per_s", rate}});
            table += "| " + name + " | " + std::to_string(n) + " | " + fmt("%.3f", ms) + " | " +
                     (o.rounds > 1 ? fmt("%.3f", *lo) + "-" + fmt("%.3f", *hi) + " | " : std::string()) +
                     fmt("%.3f", rate) + " |\n";
        }
    std::printf(
        "\nscaling: S<N> scenes, solid cylinder, %s views per run, warm-up + %d runs, %d round%s, %s, memory "
        "bandwidth %.1f GB/s before the runs and %.1f after (triad)\n\n%s",
        o.views.c_str(), o.runs, o.rounds, o.rounds == 1 ? "" : "s", cpu_model_name().c_str(), triad_before,
        triad_after, table.c_str());
    write_text_file(o.out_dir + "/scaling.md", table);
    write_text_file(o.out_dir + "/scaling.json", j.dump(2) + "\n");
    const std::string png = o.out_dir + "/scaling.png";
    if (run_plot_script("plot_bench.py", {"scaling", o.out_dir + "/scaling.json", png}))
        std::fprintf(stderr, "wrote %s\n", png.c_str());
}

}  // namespace

void register_bench(CLI::App &app) {
    auto o = std::make_shared<BenchOptions>();
    auto *cmd = app.add_subcommand(
        "bench", "error against run time: every variant, the plain C++ loop and RTK on one scene (default S256)");
    o->scene.add_to(cmd);
    cmd->add_option("--views", o->views, "views timed and measured: a count, evenly spaced (default 36), or all");
    cmd->add_option("--runs", o->runs, "timed runs after one warm-up (default 5)");
    cmd->add_option("--out-dir", o->out_dir, "tables, plots and caches (default gjp-bench)");
    cmd->add_option("--only", o->only, "only the rows whose name contains one of these (comma-separated)");
    cmd->add_flag("--cpu-only", o->cpu_only, "skip the OpenCL variants");
    cmd->add_flag("--no-rtk", o->no_rtk, "skip RTK");
    cmd->add_flag("--no-backward", o->no_backward, "skip the backprojectors");
    cmd->add_option("--rtk-python", o->rtk_python, "python with itk-rtk (default .venv-rtk/bin/python of the tree)");
    cmd->add_option("--rtk-threads", o->rtk_threads, "threads for RTK (default 2)");
    cmd->add_option("--scaling", o->scaling, "instead: time against N for the scenes S<N>, e.g. 64,128,256,512");
    cmd->add_flag("--scaling-opencl", o->scaling_opencl, "include the OpenCL variants in --scaling");
    cmd->add_option("--rounds", o->rounds,
                    "with --scaling: time every size this many times in turn and report the median of the rounds "
                    "(default 1)");
    cmd->callback([o] {
        if (o->runs < 1) throw Error("--runs must be at least 1");
        if (o->rounds < 1) throw Error("--rounds must be at least 1");
        if (o->rounds > 1 && o->scaling.empty()) throw Error("--rounds goes with --scaling");
        if (o->scaling.empty()) run_report(*o);
        else run_scaling(*o);
    });
}

}  // namespace gjp::cli
