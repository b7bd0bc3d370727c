#pragma once
// The registry of compiled variants: every AOT pipeline built into this
// library, described and callable through one interface.
#include <array>
#include <string>
#include <vector>

#include "scene.h"

struct halide_filter_metadata_t;

namespace gjp {

struct Variant {
    std::string name;   // e.g. gjp_lin_cone_cpu (the generated function)
    std::string model;  // gjp-lin, gjp-spl
    BeamKind beam;
    std::string backend;    // cpu, opencl
    std::string target;     // the Halide target it was built for
    std::string isa;        // its CPU instruction set, from the target: avx2, avx512 (sse4 for older)
    std::string schedule;   // cpu_simd, opencl, cpu_simd_column_shared
    std::string form;       // generic (any scene) or column_shared (see scene_analysis.h)
    std::string direction;  // forward (projector) or backward (backprojector)
    // Column-shared forward form: sampling planes per block of its z
    // interpolation (generators/column_shared_blocks.h), which bounds the z
    // increment it admits; 0: no block (the transpose, the gather form).
    int plane_block = 0;
    int (*argv)(void **) = nullptr;
    const halide_filter_metadata_t *(*metadata)() = nullptr;
    // The axes (x, y, z) it lets drive: all for the built-ins; a library
    // compiled for a scene (gjp compile) may leave out those that never drive.
    std::array<bool, 3> may_drive{true, true, true};
};

// The forward projectors this CPU can run (a build holds each GJP variant
// once per instruction set, variants/CMakeLists.txt; those that need
// instructions the CPU lacks are left out).
const std::vector<Variant> &builtin_variants();
// The backprojectors this CPU can run: matched transposes (model = the
// forward model whose transpose they are) and unmatched ones such as the
// voxel-driven gather.
const std::vector<Variant> &builtin_backprojectors();
// Every compiled variant, runnable here or not (gjp info).
const std::vector<Variant> &compiled_variants();
// Whether this CPU has the instruction-set features the Halide target names
// (Halide's own test: halide_can_use_target_features).
bool cpu_runs_target(const std::string &target);
// The instruction set a target names: avx512, avx2, or sse4.
std::string instruction_set_of(const std::string &target);
// The Halide target the build uses for an instruction set or GPU backend
// (avx2, avx512, opencl: cmake/GjpVariants.cmake). Throws Error for others.
std::string halide_target_of_isa(const std::string &isa);
// avx512 where this CPU runs the build's AVX-512 target, else avx2.
std::string widest_cpu_isa();
std::vector<std::string> model_names();  // distinct models, in registry order
// The generic variant (runs any scene of its beam kind), in the widest
// instruction set this CPU runs. Throws Error listing what exists when
// nothing matches.
const Variant &find_variant(const std::string &model, BeamKind beam, const std::string &backend);
// The same among `variants`; nullptr when none matches.
const Variant *widest_generic(const std::vector<Variant> &variants, const std::string &model, BeamKind beam,
                              const std::string &backend);

// The fastest variant that can run this scene: a specialised form where the
// scene's rays allow it (scene_analysis.h), else the generic one.
const Variant &pick_variant(const std::string &model, const Scene &scene, const std::string &backend);
// The same choice among `variants` (forward projectors or backprojectors):
// of generic's model, beam and backend, a specialised form that can run the
// scene, in the widest instruction set, the first listed (each ISA lists its
// fastest form first, variants/CMakeLists.txt), else generic.
const Variant &fastest_form(const std::vector<Variant> &variants, const Variant &generic, const Scene &scene);

struct SceneTraits;
bool variant_can_run(const Variant &variant, const SceneTraits &traits);

}  // namespace gjp
