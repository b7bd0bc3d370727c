#pragma once
// The registry of compiled variants: every AOT pipeline built into this
// library, described and callable through one interface.
#include <array>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "error.h"
#include "gjp/variant_kinds.h"
#include "scene.h"

struct halide_filter_metadata_t;

namespace gjp {

struct Variant {
    std::string name;  // e.g. gjp_lin_cone_cpu (the generated function)
    Model model;       // for a backprojector: the forward model it transposes, or voxel_driven
    BeamKind beam;
    Backend backend;
    std::string target;    // the Halide target it was built for
    Isa isa;               // its CPU instruction set (the host code's, for the GPU backends)
    std::string schedule;  // cpu_simd, opencl, cpu_simd_column_shared, an autoscheduler's name, ...
    Form form;
    Direction direction;
    // Column-shared forward form: sampling planes per block of its z
    // interpolation (common/gjp/column_shared_blocks.h), which bounds the z
    // increment it admits; 0: no block (the transpose, the gather form).
    int plane_block = 0;
    int (*argv)(void **) = nullptr;
    const halide_filter_metadata_t *(*metadata)() = nullptr;
    // The axes (x, y, z) it lets drive: all for the built-ins; a library
    // compiled for a scene (gjp compile) may leave out those that never drive.
    std::array<bool, 3> may_drive{true, true, true};
};

// The kinds' names (common/gjp/variant_kinds.h), for messages and tables.
template <typename Kind, typename = decltype(KindNames<Kind>::names)>
std::string to_string(Kind kind) {
    return std::string(name_of(kind));
}
template <typename Kind, typename = decltype(KindNames<Kind>::names)>
std::ostream &operator<<(std::ostream &os, Kind kind) {
    return os << name_of(kind);
}
// The kind a name at the CLI or in a file means. Throws Error naming the
// kind and listing the names it knows.
template <typename Kind>
Kind parse_kind(const std::string &name) {
    if (const std::optional<Kind> kind = kind_named<Kind>(name)) return *kind;
    std::string known;
    for (std::string_view n : KindNames<Kind>::names) known += (known.empty() ? "" : ", ") + std::string(n);
    throw Error("unknown " + std::string(KindNames<Kind>::what) + " '" + name + "' (known: " + known + ")");
}

// What a caller wants from the registry. A query names a model, beam kind,
// backend and direction; with a scene it asks for the fastest form that can
// run that scene (scene_analysis.h), without one for the generic form, which
// runs any scene of its beam kind. Unless `isa` names one, the widest
// instruction set this CPU runs is taken.
struct VariantQuery {
    // The generic form.
    VariantQuery(Model model, BeamKind beam, Backend backend = Backend::cpu, Direction direction = Direction::forward)
        : model(model), beam(beam), backend(backend), direction(direction) {}
    // The fastest form that runs `scene` (which must outlive the query).
    VariantQuery(Model model, const Scene &scene, Backend backend = Backend::cpu,
                 Direction direction = Direction::forward)
        : model(model), beam(scene.beam), backend(backend), direction(direction), scene(&scene) {}

    Model model;
    BeamKind beam;
    Backend backend;
    Direction direction;
    const Scene *scene = nullptr;
    std::optional<Isa> isa;
    // The views of one call where they are fewer than the scene's (SART's
    // updates: 1); 0: all of them.
    int64_t views_per_call = 0;
};

// The one lookup: the variant that answers the query among the compiled
// variants this CPU can run, or nullptr where none does.
const Variant *query_variant(const VariantQuery &query);
// The same, throwing an Error that lists what exists where none answers.
const Variant &find_variant(const VariantQuery &query);
// The generic form of the variant's model, beam, backend and direction (the
// variant itself where it runs every scene): what runs a slab or block whose
// shape a form cannot take.
const Variant &generic_variant_of(const Variant &variant);
// Whether the variant runs every scene of its beam kind: the generic form with
// every axis free to drive (a generic variant may leave out an axis that never
// drives its scenes, such as z in driving_axes=xy).
bool runs_every_scene(const Variant &variant);
// The schedule name of the OpenCL variants made for a CPU device (a vector of
// rays per work-item, schedules/opencl.h); the others' ("opencl") is a GPU's.
// The registry prefers the one for the kind of device the pipelines run on
// (opencl_runs_on_a_cpu).
inline constexpr const char *opencl_cpu_device_schedule = "opencl_cpu_device";
// The schedule name of the column-shared transposes that go through the volume
// in chunks of sampling planes, all views into a chunk in turn
// (generators/gjp_backward_column_shared.h); the registry takes them for
// volumes past column_shared_chunks_min_bytes (a last-level cache) and calls
// of several views, the views-outer ones elsewhere (one view a call pays two
// passes over the volume in chunks: S256, 17.7 against 14.4 ms).
inline constexpr const char *column_shared_chunks_schedule = "cpu_simd_backward_column_shared_chunks";
inline constexpr double column_shared_chunks_min_bytes = 32.0 * 1024 * 1024;

// Every variant this CPU can run, of one direction (a build holds each GJP
// variant once per instruction set, variants/CMakeLists.txt; those that need
// instructions the CPU lacks are left out), in the build's order.
const std::vector<Variant> &builtin_variants(Direction direction = Direction::forward);
// Every compiled variant, runnable here or not (gjp info).
const std::vector<Variant> &compiled_variants();
// Whether this CPU has the instruction-set features the Halide target names
// (Halide's own test: halide_can_use_target_features).
bool cpu_runs_target(const std::string &target);
// Whether the variant was built with Halide's large_buffers feature (64-bit
// buffer indexing); without it each buffer stays under 2 GiB.
bool has_large_buffers(const Variant &variant);
// The instruction set a target names.
Isa instruction_set_of(const std::string &target);
// The Halide target the build uses for an instruction set (sse41, avx2,
// avx512) or a GPU backend (opencl) (cmake/GjpVariants.cmake). Throws Error
// for others.
std::string halide_target_of_isa(const std::string &isa);
// The widest of the build's instruction sets that this CPU runs.
Isa widest_cpu_isa();
std::vector<Model> model_names();  // distinct forward models, in registry order

struct SceneTraits;
bool variant_can_run(const Variant &variant, const SceneTraits &traits);

}  // namespace gjp
