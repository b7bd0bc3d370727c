// gjp reconstruct: SIRT, SART, OS-SART, CGLS or FDK from a projection file;
// writes the volume and PNGs of its central axial and sagittal slices.
#include <cmath>
#include <cstdio>
#include <memory>

#include "cli.h"
#include "gjp/backward.h"
#include "gjp/forward.h"
#include "gjp/image_io.h"
#include "gjp/mapped_file.h"
#include "gjp/phantom.h"
#include "gjp/reconstruction.h"
#include "gjp/registry.h"
#include "gjp/volume_output.h"
#include "memory_limit.h"
#include "ranks.h"

namespace gjp::cli {

namespace {

struct ReconstructOptions {
    SceneOptions scene;
    std::string projections, algorithm = "sart", backprojector, backend = "auto";
    Model projector = Model::gjp_lin;
    std::string filter = "ram-lak", out, png, window = "0.16,0.32", reference;
    int iterations = 10;
    int views = 0;  // an evenly spaced subset; 0: all
    double relaxation = 1.0, time_limit = 0.0;
    int64_t subsets = 0;
    bool nonneg = false, exact_residual = false;
    MemoryLimitOption memory;
    int64_t slab_planes = 0;  // 0: blocks only where a call cannot take the whole volume
};

std::string without_extension(const std::string &path) {
    const size_t slash = path.find_last_of('/'), dot = path.find_last_of('.');
    return dot == std::string::npos || (slash != std::string::npos && dot < slash) ? path : path.substr(0, dot);
}

// The central axial slice (z = Nz / 2; rows y, columns x) and the central
// sagittal slice (x = Nx / 2; rows z from the top, columns y), gathered from
// the planes z0 .. z0 + nz - 1 of a volume in the file layout at `planes`
// (all of a Volume, or one slab of a mapped file while its pages are in).
struct CentralSlices {
    std::array<int64_t, 3> shape;
    std::vector<float> axial, sagittal;
    explicit CentralSlices(const std::array<int64_t, 3> &n)
        : shape(n), axial(size_t(n[0] * n[1])), sagittal(size_t(n[2] * n[1])) {}
    void take(const float *planes, int64_t z0, int64_t nz) {
        const int64_t nx = shape[0], ny = shape[1];
        for (int64_t z = z0; z < z0 + nz; z++) {
            const float *plane = planes + size_t((z - z0) * nx * ny);
            if (z == shape[2] / 2) std::copy_n(plane, axial.size(), axial.begin());
            for (int64_t y = 0; y < ny; y++)
                sagittal[size_t((shape[2] - 1 - z) * ny + y)] = plane[size_t(y * nx + nx / 2)];
        }
    }
    void write(const std::string &prefix, float lo, float hi) const {
        write_png(prefix + "_axial.png", axial.data(), shape[1], shape[0], lo, hi);
        write_png(prefix + "_sagittal.png", sagittal.data(), shape[2], shape[1], lo, hi);
    }
};

void write_slices(const std::string &prefix, const Volume &v, float lo, float hi) {
    CentralSlices slices(v.shape);
    slices.take(v.data.data(), 0, v.shape[2]);
    slices.write(prefix, lo, hi);
}

// FDK whose volume does not fit in memory beside its projections: written
// slab by slab through a memory map (of the .raw output, or of a .tif or
// .exr output's scratch .raw: SlabbedVolumeOutput), never whole; each slab
// gives its part of the slices before its pages go.
void fdk_past_memory(const ReconstructOptions &o, const Scene &scene, const Projections &b, const FdkOptions &fo,
                     double room, const std::array<float, 2> &window) {
    const auto t0 = std::chrono::steady_clock::now();
    const Projections q = fdk_filtered(b, scene, fo);
    const size_t plane = size_t(scene.volume.shape[0] * scene.volume.shape[1]);
    SlabbedVolumeOutput out(o.out, scene.volume.shape);
    CentralSlices slices(scene.volume.shape);
    SlabSettings slabs = slab_settings(room, "fdk", [&](const ZSlab &slab) {
        slices.take(out.data() + size_t(slab.z0) * plane, slab.z0, slab.nz);
        out.flush(size_t(slab.z0) * plane, size_t(slab.nz) * plane);
    });
    slabs.planes = o.slab_planes;
    fdk_backproject(q, scene, fo, out.data(), slabs);
    const double s = seconds_since(t0);
    const std::string prefix = o.png.empty() ? without_extension(o.out) : o.png;
    out.commit();
    slices.write(prefix, window[0], window[1]);
    std::fprintf(
        stderr,
        "fdk (%s, voxel-driven backprojection): %s in %.2f s, written slab by slab -> %s, %s_{axial,sagittal}.png\n",
        to_string(fo.window), shape_text(scene.volume.shape).c_str(), s, o.out.c_str(), prefix.c_str());
    if (!o.reference.empty())
        std::fprintf(stderr, "--reference: not compared (the volume was written slab by slab, never held whole)\n");
}

// What an iterative method holds whole, about: four volumes in the pipeline
// layout (the iterate, the correction or CGLS's two directions, the column
// sums, the result in the file layout) and four projection stacks (the
// measurements, their subsets, the row sums, the residual).
double iterate_bytes(const Scene &scene) {
    return 4.0 * 4.0 * double(NativeLayout(scene).size()) + 4.0 * projection_stack_bytes(scene);
}

// Error unless an iterative method's iterates fit in `limit`.
void check_iterates_fit(const Scene &scene, double limit) {
    const double held = iterate_bytes(scene);
    if (held > limit)
        throw Error("an iterative method holds its volumes and projections whole: about " + byte_text(held) +
                    " for the " + shape_text(scene.volume.shape) + " volume and " + std::to_string(scene.n_angles()) +
                    " views, more than the memory limit of " + byte_text(limit) + " (--memory-limit)");
}

// The operator pair of an iterative method whose iterates fit in `limit`
// (check_iterates_fit): one call per operator where the variants take the
// whole volume (and slab_planes is 0), else blocks of planes (BlockedPair)
// that fit one call and the memory the iterates leave.
std::unique_ptr<LinearOperator> iterative_operator(const Scene &scene, const Variant &forward, const Variant &backward,
                                                   double limit, int64_t slab_planes) {
    const double scratch = std::max(0.0, limit - iterate_bytes(scene));
    const int64_t most = block_planes(scene, forward, backward, scratch);
    const int64_t planes = slab_planes > 0 ? std::min(most, slab_planes) : most;
    const NativeLayout whole(scene);
    if (planes >= whole.shape[0]) return std::make_unique<ProjectorPair>(scene, forward, backward);
    auto blocked = std::make_unique<BlockedPair>(scene, forward, backward, planes);
    if (Ranks::is_root())
        std::fprintf(stderr, "the volume in %lld blocks of at most %lld planes along %c, one call each\n",
                     (long long)blocked->layout().blocks(), (long long)planes, "xyz"[whole.order.world[0]]);
    return blocked;
}

// Subsets of views an iterative method updates by: one (all views) for SIRT
// and CGLS, one view each for SART (or --subsets), 10 for OS-SART unless
// --subsets says otherwise.
int64_t update_subsets(const ReconstructOptions &o, const Scene &scene) {
    const std::string &a = o.algorithm;
    if (a == "sirt" || a == "cgls") return 1;
    if (o.subsets > 0) return o.subsets;
    return a == "sart" ? scene.n_angles() : 10;
}

// An iterative method's forward projector and backprojector. Every method
// takes the fastest forms: the same operators as the generic pair with
// another order of additions, so a GJP model's column-shared transpose is
// still its forward projector's adjoint (to float rounding), which CGLS needs.
std::pair<const Variant *, const Variant *> iterative_variants(const ReconstructOptions &o, const Scene &scene,
                                                               Backend backend) {
    const Variant &forward = find_variant({o.projector, scene, backend});
    const Model backward_model = o.backprojector.empty() ? o.projector : parse_kind<Model>(o.backprojector);
    const int64_t subsets = update_subsets(o, scene);
    const Variant &backward =
        default_backprojector(backward_model, scene, backend, (scene.n_angles() + subsets - 1) / subsets);
    if (!o.backprojector.empty() && backward_model != Model::voxel_driven && backward.model != backward_model)
        throw Error("no compiled backprojector for model '" + o.backprojector + "'");
    return {&forward, &backward};
}

// The options of an iterative method as the command line gives them;
// `column_sums_budget` is the memory its column sums may take (0: as
// IterativeOptions says).
IterativeOptions iterative_options(const ReconstructOptions &o, const Scene &scene, double column_sums_budget) {
    IterativeOptions io;
    io.iterations = o.iterations;
    io.relaxation = o.relaxation;
    io.nonnegative = o.nonneg;
    io.time_limit_s = o.time_limit;
    io.exact_residual = o.exact_residual;
    io.column_sums_budget_bytes = column_sums_budget;
    io.subsets = update_subsets(o, scene);
    io.progress = [](const IterationReport &r) {
        if (!Ranks::is_root()) return;
        std::printf("iteration %d: residual %.6g (%.1f s)\n", r.iteration, r.residual, r.seconds);
        std::fflush(stdout);
    };
    return io;
}

// Where a SIRT / OS-SART run's time went.
void print_time_report(const IterativeResult &r, bool exact_residual, const std::string &algorithm) {
    // (CGLS has no row or column sums: its set-up is the first residual and
    // direction.)
    const bool cgls_method = algorithm == "cgls";
    const std::string sums =
        cgls_method ? std::string() : fmt(", column sums recomputed %.2f s", r.column_sums_seconds);
    std::fprintf(stderr,
                 "time: set-up (%s) %.2f s; iterations %.2f s, of which forward projection %.2f s, backprojection "
                 "%.2f s%s, the rest (residuals, updates%s) %.2f s\n",
                 cgls_method ? "the first residual and direction" : "row and column sums", r.setup_seconds,
                 r.iteration_seconds, r.forward_seconds, r.backward_seconds, sums.c_str(),
                 exact_residual ? ", exact residuals" : "",
                 r.iteration_seconds - r.forward_seconds - r.backward_seconds - r.column_sums_seconds);
}

// Bytes an iterative method past memory holds besides its slabs: SIRT four
// projection stacks (the measurements, the row sums, the residual, ones),
// CGLS three (the measurements, the residual, A p).
double stacks_past_memory(const Scene &scene, const std::string &algorithm) {
    return (algorithm == "cgls" ? 3.0 : 4.0) * projection_stack_bytes(scene);
}

// The room it gives its slabs (the planes of its mapped volumes included)
// and SIRT its column sums under `limit`: the limit less its stacks.
double slab_room_past_memory(const Scene &scene, const std::string &algorithm, double limit) {
    return limit - stacks_past_memory(scene, algorithm);
}

// This rank's part of the volume's z planes, [first, end), and its scene
// (the whole scene for one process).
struct RankPlanes {
    int64_t first = 0, end = 0;
    Scene scene;
};
RankPlanes rank_planes(const Scene &scene) {
    const auto [first, end] = part_of(scene.volume.shape[2], Ranks::rank(), Ranks::size());
    return {first, end, Ranks::size() > 1 ? slab_scene(scene, {first, end - first}) : scene};
}

// SIRT or CGLS whose iterates do not fit in memory: the iterate is the .raw
// output itself (or a .tif or .exr output's scratch .raw), memory-mapped,
// gone through slab by slab in every pass (sirt_in_slabs, cgls_in_slabs);
// CGLS's two directions lie in scratch .raw files beside it. After each slab
// its pages go; the slices are taken from the iterate's last pass.
//
// Under mpirun the ranks split the volume's z planes (part_of): each runs
// the method in slabs on its own planes, its forward projections (and CGLS's
// norms) summed over all ranks (SplitVolume), within its own --memory-limit.
// Rank 0's planes lie in the output's memory map, the other ranks' in a
// scratch .raw of their own beside it; at the end they land in the output,
// in rank order, a piece at a time.
void iterate_past_memory(const ReconstructOptions &o, const Scene &scene, const Projections &b, const Variant &forward,
                         const Variant &backward, double limit, const std::array<float, 2> &window) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string &a = o.algorithm;
    const bool cgls_method = a == "cgls";
    const size_t plane = size_t(scene.volume.shape[0] * scene.volume.shape[1]);
    const bool root = Ranks::is_root(), split_over_ranks = Ranks::size() > 1;
    const RankPlanes part = rank_planes(scene);
    const Scene &mine = part.scene;
    const int64_t z_first = part.first, z_end = part.end;
    const size_t voxels = size_t(mine.volume.voxels());
    const std::string tag = split_over_ranks ? ".rank" + std::to_string(Ranks::rank()) : "";
    std::unique_ptr<SlabbedVolumeOutput> out;  // rank 0
    std::unique_ptr<MappedRawOutput> scratch;  // the other ranks' iterate
    if (root) out = std::make_unique<SlabbedVolumeOutput>(o.out, scene.volume.shape);
    else scratch = std::make_unique<MappedRawOutput>(o.out + tag + ".raw", voxels);
    float *x = root ? out->data() : scratch->data();
    // CGLS's directions (never committed: removed at the end).
    std::unique_ptr<MappedRawOutput> s_dir, p_dir;
    if (cgls_method) {
        s_dir = std::make_unique<MappedRawOutput>(o.out + tag + ".s.raw", voxels);
        p_dir = std::make_unique<MappedRawOutput>(o.out + tag + ".p.raw", voxels);
    }
    auto let_x_go = [&](size_t at, size_t n) { root ? out->flush(at, n) : scratch->flush(at, n); };
    CentralSlices slices(scene.volume.shape);
    // (Slabs of this rank's planes, named by their z in the whole volume.
    // SIRT's slab callbacks follow its iterate; CGLS lets its volumes go
    // itself.)
    SlabSettings slabs = slab_settings(slab_room_past_memory(scene, a, limit), a, [&](const ZSlab &slab) {
        if (cgls_method) return;
        const size_t at = size_t(slab.z0 - z_first) * plane, n = size_t(slab.nz) * plane;
        if (root) slices.take(x + at, slab.z0, slab.nz);
        let_x_go(at, n);
    });
    if (z_first > 0)
        slabs.progress = [progress = slabs.progress, z_first](size_t done, size_t count, const ZSlab &slab) {
            progress(done, count, {slab.z0 + z_first, slab.nz});
        };
    slabs.planes = o.slab_planes;
    // (SIRT's column sums as the room allows: plan_sirt_in_slabs.)
    const IterativeOptions io = iterative_options(o, scene, 0.0);
    const std::string what =
        a + " (" + forward.name + " / " + backward.name +
        (cgls_method ? std::string()
                     : ", lambda " + std::to_string(o.relaxation) + (o.nonneg ? ", non-negative" : "")) +
        ")";
    if (root)
        std::fprintf(
            stderr,
            "%s: %d iteration(s) at most, past memory: the volume in z-slabs through a memory map of %s%s%s%s\n",
            what.c_str(), o.iterations, o.out.c_str(),
            out->through_scratch() ? "'s scratch .raw (written into it plane by plane at the end)" : "",
            cgls_method ? ", its two directions in scratch .raw files beside it" : "",
            split_over_ranks ? ("; its z planes split over " + std::to_string(Ranks::size()) + " ranks").c_str() : "");
    const SplitVolume over_ranks{[](float *p, size_t n) { Ranks::sum(p, n); },
                                 [](float v) { return Ranks::largest(v); }, [](double v) { return Ranks::total(v); }};
    const SplitVolume *split = split_over_ranks ? &over_ranks : nullptr;
    auto on_pass = [root, a](const std::string &pass) {
        if (root) std::fprintf(stderr, "%s: %s\n", a.c_str(), pass.c_str());
    };
    IterativeResult r;
    if (cgls_method) {
        CglsVolumes v{x, s_dir->data(), p_dir->data(), [&](float *array, size_t at, size_t n) {
                          if (array == x) let_x_go(at, n);
                          else (array == s_dir->data() ? s_dir : p_dir)->flush(at, n);
                      }};
        r = cgls_in_slabs(forward, backward, mine, b, io, v, slabs, on_pass, split);
        s_dir.reset();
        p_dir.reset();
        // The slices, from the iterate as it ended (rank 0's planes), a
        // quarter of the room at a time.
        const int64_t per_read =
            std::max<int64_t>(1, int64_t(0.25 * slab_room_past_memory(scene, a, limit) / (4.0 * double(plane))));
        if (root)
            for (int64_t z0 = 0; z0 < z_end; z0 += per_read) {
                const int64_t nz = std::min<int64_t>(per_read, z_end - z0);
                slices.take(x + size_t(z0) * plane, z0, nz);
                let_x_go(size_t(z0) * plane, size_t(nz) * plane);
            }
    } else {
        r = sirt_in_slabs(forward, backward, mine, b, io, x, slabs, on_pass, split);
    }
    if (split_over_ranks) {
        std::vector<size_t> offset, count;
        Ranks::parts(scene.volume.shape[2], plane, offset, count);
        int64_t landed_planes = z_end;  // rank 0's own: in place, their slices taken
        Ranks::gather_to_root(x, root ? out->data() : nullptr, offset, count, [&](size_t end) {
            const int64_t now = int64_t(end / plane);
            if (now <= landed_planes) return;
            slices.take(x + size_t(landed_planes) * plane, landed_planes, now - landed_planes);
            out->flush(size_t(landed_planes) * plane, size_t(now - landed_planes) * plane);
            landed_planes = now;
        });
    }
    if (!root) return;
    if (!cgls_method)
        std::fprintf(
            stderr, "column sums %s\n",
            r.column_sums == "recomputed" ? "remade per slab in each iteration" : ("kept as " + r.column_sums).c_str());
    print_time_report(r, o.exact_residual, a);
    if (r.stopped_by_time_limit)
        std::fprintf(stderr, "stopped by the time limit after %zu iteration(s)\n", r.history.size());
    const double seconds = seconds_since(t0);
    const std::string prefix = o.png.empty() ? without_extension(o.out) : o.png;
    out->commit();
    slices.write(prefix, window[0], window[1]);
    std::fprintf(stderr, "%s: %s in %.2f s, written slab by slab -> %s, %s_{axial,sagittal}.png\n", what.c_str(),
                 shape_text(scene.volume.shape).c_str(), seconds, o.out.c_str(), prefix.c_str());
    if (!o.reference.empty())
        std::fprintf(stderr, "--reference: not compared (the volume was written slab by slab, never held whole)\n");
}

void run_reconstruct(const ReconstructOptions &o) {
    const Scene scene = view_subset(o.scene.build(), o.views);
    const Backend backend = choose_backend(o.backend);
    const auto window = parse_list<2, float>(o.window, "--window");
    const std::string &a = o.algorithm;
    if (a != "sirt" && a != "sart" && a != "os-sart" && a != "cgls" && a != "fdk")
        throw Error("--algorithm must be sirt, sart, os-sart, cgls or fdk, got '" + a + "'");
    if (o.time_limit < 0.0 || !std::isfinite(o.time_limit)) throw Error("--time-limit must be >= 0 seconds");
    const FilterWindow filter = parse_filter_window(o.filter);
    // Refused before the projections are read.
    if (a == "fdk" && Ranks::size() > 1) throw Error("--algorithm fdk runs as one process, not under mpirun");
    // (Each rank would stop after its own number of iterations, and wait.)
    if (o.time_limit > 0 && Ranks::size() > 1) throw Error("--time-limit runs as one process, not under mpirun");
    if (o.slab_planes < 0) throw Error("--slab-planes must be >= 1");
    const double limit = o.memory.bytes();
    // FDK holds the projections twice (as read, filtered) and the volume
    // twice (in the pipeline layout and the file layout), unless its output
    // is written slab by slab.
    const double fdk_stack = 2.0 * projection_stack_bytes(scene), volume = 4.0 * double(scene.volume.voxels());
    const bool past_memory = a == "fdk" && fdk_stack + 2.0 * volume > limit;
    if (a == "fdk" && fdk_stack >= limit)
        throw Error("FDK's projections (" + byte_text(fdk_stack) + ", as read and filtered) do not fit in the " +
                    "memory limit of " + byte_text(limit));
    // SIRT and CGLS past memory go slab by slab through their output's
    // memory map; SART and OS-SART hold their iterates whole.
    const bool slabbed = (a == "sirt" || a == "cgls") && iterate_bytes(scene) > limit;
    if (slabbed) {
        const std::string method = a == "cgls" ? "CGLS" : "SIRT";
        // (Under mpirun each rank takes its part of the z planes.)
        if (scene.volume.shape[2] < Ranks::size())
            throw Error(method + " past memory splits the volume's " + std::to_string(scene.volume.shape[2]) +
                        " z planes over the ranks: fewer planes than the " + std::to_string(Ranks::size()) + " ranks");
        const RankPlanes mine = rank_planes(scene);
        const double stacks = stacks_past_memory(scene, a);
        if (stacks >= limit)
            throw Error(method + " past memory holds " + (a == "cgls" ? "three" : "four") + " projection stacks (" +
                        byte_text(stacks) + "), more than the memory limit of " + byte_text(limit) +
                        " (--memory-limit)");
        // (Error here, before the projections are read, when not one plane fits.)
        SlabSettings room;
        room.memory_bytes = slab_room_past_memory(scene, a, limit);
        room.planes = o.slab_planes;
        const auto [forward, backward] = iterative_variants(o, scene, backend);
        if (a == "cgls") plan_cgls_in_slabs(mine.scene, *forward, *backward, room);
        else plan_sirt_in_slabs(mine.scene, *forward, *backward, room, 0.0);
    } else if (a != "fdk") {
        try {
            check_iterates_fit(scene, limit);
        } catch (const Error &e) {
            throw Error(std::string(e.what()) + "; past memory only --algorithm sirt and cgls run, slab by slab");
        }
    }
    const Projections b = read_projections(o.projections, {scene.n_angles(), scene.detector.rows, scene.detector.cols});
    const auto t0 = std::chrono::steady_clock::now();
    Volume x;
    std::string what;
    if (a == "fdk") {
        const FdkOptions fo{filter, backend};
        if (past_memory || (o.slab_planes > 0 && is_raw_path(o.out))) {
            fdk_past_memory(o, scene, b, fo, mapped_slab_room(limit - fdk_stack), window);
            return;
        }
        x = Volume(scene.volume.shape);
        SlabSettings slabs = slab_settings(limit - fdk_stack - volume, "fdk");
        slabs.planes = o.slab_planes;
        fdk_backproject(fdk_filtered(b, scene, fo), scene, fo, x.data.data(), slabs);
        what = std::string("fdk (") + to_string(filter) + ", voxel-driven backprojection)";
    } else {
        const auto [forward, backward] = iterative_variants(o, scene, backend);
        const Variant &forward_variant = *forward, &backward_variant = *backward;
        if (slabbed) {
            iterate_past_memory(o, scene, b, forward_variant, backward_variant, limit, window);
            return;
        }
        const std::unique_ptr<LinearOperator> pair =
            iterative_operator(scene, forward_variant, backward_variant, limit, o.slab_planes);
        // Under mpirun every projection and backprojection is split over the
        // ranks by views; each rank then holds the whole iterate.
        const RankSplitOperator split(*pair);
        const LinearOperator &op = Ranks::size() > 1 ? static_cast<const LinearOperator &>(split) : *pair;
        const IterativeOptions io = iterative_options(o, scene, std::max(1.0, limit - iterate_bytes(scene)));
        what = a + " (" + forward_variant.name + " / " + backward_variant.name + ", " + std::to_string(io.subsets) +
               " subset(s), lambda " + std::to_string(o.relaxation) + (o.nonneg ? ", non-negative" : "") + ")";
        if (Ranks::is_root())
            std::fprintf(stderr, "%s: %d iteration(s) at most%s\n", what.c_str(), o.iterations,
                         a == "cgls" ? "" : ", column sums: a backprojection of ones per subset");
        const IterativeResult r = a == "cgls" ? cgls(op, b, io) : a == "sirt" ? sirt(op, b, io) : os_sart(op, b, io);
        if (!r.column_sums.empty() && Ranks::is_root()) {
            std::fprintf(stderr, "column sums kept as %s\n", r.column_sums.c_str());
            // Where they were remade only for want of memory: the limit that
            // would keep them in bfloat16 (the budget is the limit less the
            // iterates, as above), if this machine has it.
            const double bfloat16_bytes = r.column_sums_bfloat16_bytes_short;
            const double keeps = std::ceil((iterate_bytes(scene) + bfloat16_bytes) / double(1 << 20));
            if (bfloat16_bytes > 0.0 && keeps * double(1 << 20) <= 0.9 * physical_memory_bytes())
                std::fprintf(stderr,
                             "  (in bfloat16 they would take %s: --memory-limit %.0fM keeps them, one "
                             "backprojection fewer per update)\n",
                             byte_text(bfloat16_bytes).c_str(), keeps);
        }
        if (Ranks::is_root()) print_time_report(r, o.exact_residual, a);
        if (r.stopped_by_time_limit)
            std::fprintf(stderr, "stopped by the time limit after %zu iteration(s)\n", r.history.size());
        x = r.volume;
    }
    const double s = seconds_since(t0);
    if (!Ranks::is_root()) return;
    write_volume(o.out, x);
    const std::string prefix = o.png.empty() ? without_extension(o.out) : o.png;
    write_slices(prefix, x, window[0], window[1]);
    std::fprintf(stderr, "%s: %s in %.2f s%s -> %s, %s_{axial,sagittal}.png\n", what.c_str(),
                 shape_text(x.shape).c_str(), s, ranks_text().c_str(), o.out.c_str(), prefix.c_str());
    if (!o.reference.empty()) {
        const Volume ref =
            o.reference == "shepp-logan" ? shepp_logan(scene.volume) : read_volume(o.reference, scene.volume.shape);
        const double e = relative_l2(ref, x, field_of_view(scene));
        std::printf("relative l2 error in the field of view: %.6f\n", e);
    }
}

}  // namespace

void register_reconstruct(CLI::App &app) {
    auto o = std::make_shared<ReconstructOptions>();
    auto *cmd =
        app.add_subcommand("reconstruct", "reconstruct a volume from projections (SIRT, SART, OS-SART, CGLS, FDK)");
    o->scene.add_to(cmd);
    cmd->add_option("--projections", o->projections, "projection file (.raw, .tif, .exr)")->required();
    cmd->add_option("--algorithm", o->algorithm, "sirt, sart, os-sart, cgls or fdk (default sart)");
    add_kind_option(cmd, "--projector", o->projector, "forward model in the loop (gjp-lin, gjp-spl, ...)");
    cmd->add_option("--backprojector", o->backprojector,
                    "voxel-driven, or a forward model whose transpose to use (default: the projector's "
                    "transpose where compiled, else voxel-driven)");
    cmd->add_option("--iterations", o->iterations, "at most this many iterations (default 10)");
    cmd->add_option("--views", o->views, "N: an evenly spaced subset of N of the scene's views (default: all)");
    cmd->add_option("--relaxation", o->relaxation, "lambda in (0, 2) (default 1)");
    cmd->add_option("--subsets", o->subsets, "os-sart: number of subsets (default 10); sart: one view each");
    cmd->add_flag("--nonneg", o->nonneg, "clamp the volume at 0 after each update");
    cmd->add_flag("--exact-residual", o->exact_residual,
                  "sirt, sart, os-sart: print ||b - A x|| after each iteration (a forward projection of every "
                  "view), instead of the residual the sweep measured on its way");
    cmd->add_option("--filter", o->filter, "fdk window: ram-lak, shepp-logan, cosine, hamming, hann");
    cmd->add_option("--time-limit", o->time_limit, "seconds: stop after the iteration that passes it");
    cmd->add_option("--backend", o->backend, "cpu, opencl, or auto (OpenCL on a GPU, else CPU)");
    cmd->add_option("--out", o->out, "volume file (.raw, .tif, .exr)")->required();
    cmd->add_option("--png", o->png, "prefix of the slice PNGs (default: --out without its extension)");
    cmd->add_option("--window", o->window, "grey window LO,HI of the PNGs (default 0.16,0.32)");
    cmd->add_option("--reference", o->reference,
                    "shepp-logan (rasterised on the scene's grid) or a volume file: print the relative l2 "
                    "error in the field of view");
    o->memory.add_to(cmd,
                     "SART and OS-SART hold their volumes whole and refuse a run that does not fit; SIRT, CGLS "
                     "and FDK go slab by slab through a memory map where it does not fit whole (of the .raw output; "
                     "a .tif or .exr is made in a scratch .raw beside it, then written plane by plane)");
    cmd->add_option("--slab-planes", o->slab_planes,
                    "N: each pipeline call takes at most N planes of the volume (default: the whole volume where "
                    "the variants can index it, else the most that fit 2 GiB per buffer and the memory limit)");
    cmd->callback([o] { run_reconstruct(*o); });
}

}  // namespace gjp::cli
