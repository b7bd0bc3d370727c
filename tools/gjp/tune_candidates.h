#pragma once
// The schedules `gjp tune` tries: a sweep of the generator's schedule knobs
// (gjp_forward_generator.cpp, schedules/) and Halide's three autoschedulers,
// for one model, beam and target.
#include <map>
#include <string>
#include <vector>

#include "gjp/registry.h"

namespace gjp::tune {

struct Candidate {
    std::string label;  // short, for the table: "generic vw=8 unroll=2"
    Form form = Form::generic;
    // Schedule GeneratorParams only (vector_width, unroll, parallel,
    // volume_layout, ray_group, tile_rows, tile_cols, estimate_size,
    // machine_params); kernel, beam and column_shared are added from the form.
    std::map<std::string, std::string> params;
    std::string autoscheduler;  // "", Mullapudi2016, Adams2019, Li2018
    bool is_default = false;    // today's built-in schedule of its form and target
};

// isa: avx2, avx512 (CPU-SIMD schedules) or opencl. estimate_size, estimate_angles: N and the
// projections of the timed scene (the autoschedulers' estimates).
// machine_params: "threads,cache bytes,balance".
// column_shared_too: the scene allows the column-shared form (CPU only).
// z_never_drives: the scene allows the generic form for such scenes
// (driving_axes=xy, the built-in *_cpu_xy variants), tuned as a scene class
// of its own (beam/generic_xy).
std::vector<Candidate> sweep(const std::string &isa, int estimate_size, int estimate_angles,
                             const std::string &machine_params, bool column_shared_too, bool z_never_drives);

// The GeneratorParams of a candidate for one model ("gjp-lin") and beam.
std::map<std::string, std::string> generator_params(const Candidate &c, const std::string &model,
                                                    const std::string &beam);

}  // namespace gjp::tune
