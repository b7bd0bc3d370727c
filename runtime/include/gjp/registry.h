#pragma once
// The registry of compiled variants: every AOT pipeline built into this
// library, described and callable through one interface.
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
    std::string schedule;  // cpu_simd, opencl
    int (*argv)(void **) = nullptr;
    const halide_filter_metadata_t *(*metadata)() = nullptr;
};

const std::vector<Variant> &builtin_variants();
std::vector<std::string> model_names();  // distinct models, in registry order
// Throws Error listing what exists when nothing matches.
const Variant &find_variant(const std::string &model, BeamKind beam, const std::string &backend);

}  // namespace gjp
