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
    std::string name;      // e.g. gjp_lin_cone_cpu (the generated function)
    std::string model;     // gjp-lin, gjp-spl
    BeamKind beam;
    std::string backend;   // cpu, opencl
    std::string target;    // the Halide target it was built for
    std::string schedule;  // cpu_simd, opencl, cpu_simd_column_shared
    std::string form;      // generic (any scene) or column_shared (see scene_analysis.h)
    std::string direction; // forward (projector) or backward (backprojector)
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

// The forward projectors.
const std::vector<Variant> &builtin_variants();
// The backprojectors: matched transposes (model = the forward model whose
// transpose they are) and unmatched ones such as the voxel-driven gather.
const std::vector<Variant> &builtin_backprojectors();
std::vector<std::string> model_names();  // distinct models, in registry order
// The generic variant (runs any scene of its beam kind). Throws Error listing
// what exists when nothing matches.
const Variant &find_variant(const std::string &model, BeamKind beam, const std::string &backend);

// The fastest variant that can run this scene: a specialised form where the
// scene's rays allow it (scene_analysis.h), else the generic one.
const Variant &pick_variant(const std::string &model, const Scene &scene, const std::string &backend);
// The same choice among `variants` (forward projectors or backprojectors):
// the first of generic's model, beam and backend in a specialised form that
// can run the scene (column-shared blocks listed largest first), else generic.
const Variant &fastest_form(const std::vector<Variant> &variants, const Variant &generic, const Scene &scene);

struct SceneTraits;
bool variant_can_run(const Variant &variant, const SceneTraits &traits);

}  // namespace gjp
