#include "tune_candidates.h"

#include "gjp/error.h"

namespace gjp::tune {

namespace {

std::string knob_label(const std::map<std::string, std::string> &params) {
    static const std::map<std::string, std::string> short_names = {{"vector_width", "vw"},
                                                                   {"unroll", "unroll"},
                                                                   {"parallel", "par"},
                                                                   {"volume_layout", "layout"},
                                                                   {"ray_group", "group"},
                                                                   {"tile_rows", "tile_rows"},
                                                                   {"tile_cols", "tile_cols"},
                                                                   {"plane_block", "block"},
                                                                   {"walk", "walk"},
                                                                   {"gathers", "gathers"},
                                                                   {"driving_axes", "axes"},
                                                                   {"prefetch_planes", "prefetch"},
                                                                   {"column_planes", "column_planes"},
                                                                   {"rays_per_work_item", "rays"}};
    if (params.empty() || (params.size() == 1 && params.count("parallel"))) {
        std::string out = params.empty() ? "" : "par=" + params.at("parallel") + " ";
        return out + "vw=natural";
    }
    std::string out;
    for (const auto &[k, v] : params) {
        const auto it = short_names.find(k);
        if (it == short_names.end()) continue;
        out += (out.empty() ? "" : " ") + it->second + "=" + v;
    }
    return out;
}

Candidate manual(Form form, std::map<std::string, std::string> params, bool is_default = false) {
    Candidate c;
    c.form = form;
    c.label = to_string(form) + " " + knob_label(params) + (is_default ? " (default)" : "");
    c.params = std::move(params);
    c.is_default = is_default;
    return c;
}

Candidate automatic(Form form, const std::string &autoscheduler, int estimate_size, int estimate_angles,
                    const std::string &machine_params) {
    Candidate c;
    c.form = form;
    c.autoscheduler = autoscheduler;
    c.label = to_string(form) + " " + autoscheduler;
    c.params = {{"estimate_size", std::to_string(estimate_size)},
                {"estimate_angles", std::to_string(estimate_angles)},
                {"machine_params", machine_params}};
    return c;
}

}  // namespace

std::vector<Candidate> sweep(const std::string &isa, int estimate_size, int estimate_angles,
                             const std::string &machine_params, bool column_shared_too, bool z_never_drives) {
    std::vector<Candidate> out;
    const char *autoschedulers[] = {"Mullapudi2016", "Adams2019", "Li2018"};
    if (isa == "avx2" || isa == "avx512") {
        // Generic form: the default (the target's natural vector width) first,
        // then one knob at a time around it, then the vector width against
        // the unrolling.
        out.push_back(manual(Form::generic, {}, true));
        for (const char *vw : {"8", "16", "32"})
            for (const char *u : {"1", "2", "4"})
                out.push_back(manual(Form::generic, {{"vector_width", vw}, {"unroll", u}}));
        out.push_back(manual(Form::generic, {{"parallel", "columns"}}));
        // The vectors of a column in step, plane by plane (volume lines from L1).
        for (const char *vw : {"8", "16"})
            out.push_back(manual(Form::generic, {{"vector_width", vw}, {"walk", "column"}}));
        // The neighbours read by gather instructions (fast on some CPUs only).
        for (const char *vw : {"8", "16"})
            out.push_back(manual(Form::generic, {{"vector_width", vw}, {"gathers", "true"}}));
        // Groups of two vectors share one clipped sampling loop.
        out.push_back(manual(Form::generic, {{"vector_width", "16"}, {"ray_group", "32"}}));
        out.push_back(manual(Form::generic, {{"vector_width", "8"}, {"ray_group", "16"}}));
        for (const char *vw : {"8", "16"})
            out.push_back(manual(Form::generic, {{"vector_width", vw}, {"volume_layout", "x_fastest"}}));
        for (const char *a : autoschedulers)
            out.push_back(automatic(Form::generic, a, estimate_size, estimate_angles, machine_params));
        if (z_never_drives) {
            // Where z never drives: each z pair one 64-bit read per lane.
            const std::map<std::string, std::string> xy = {{"driving_axes", "xy"}};
            auto with = [&](std::map<std::string, std::string> knobs) {
                knobs.insert(xy.begin(), xy.end());
                return knobs;
            };
            out.push_back(manual(Form::generic, xy, true));
            for (const char *vw : {"8", "16"})
                for (const char *u : {"1", "2"})
                    out.push_back(manual(Form::generic, with({{"vector_width", vw}, {"unroll", u}})));
            for (const char *vw : {"8", "16"})
                out.push_back(manual(Form::generic, with({{"vector_width", vw}, {"walk", "column"}})));
            out.push_back(manual(Form::generic, with({{"vector_width", "8"}, {"gathers", "true"}})));
            out.push_back(manual(Form::generic, with({{"vector_width", "16"}, {"ray_group", "32"}})));
        }
        if (column_shared_too) {
            out.push_back(manual(Form::column_shared, {}, true));
            for (const char *vw : {"4", "8", "16", "32"})
                out.push_back(manual(Form::column_shared, {{"vector_width", vw}}));
            // Smaller blocks of sampling planes (4 lanes), and no blocks (a
            // gather per row and plane, the form before blocks).
            for (const char *block : {"4", "0"}) out.push_back(manual(Form::column_shared, {{"plane_block", block}}));
            // The gather's volume lines prefetched other distances ahead (0:
            // none; schedules/plane_prefetch.h).
            for (const char *ahead : {"0", "2", "8"})
                out.push_back(manual(Form::column_shared, {{"plane_block", "0"}, {"prefetch_planes", ahead}}));
            // The gather's plane loop over every plane of the volume
            // (schedules/column_planes.h).
            out.push_back(manual(Form::column_shared, {{"plane_block", "0"}, {"column_planes", "false"}}));
            for (const char *a : autoschedulers)
                out.push_back(automatic(Form::column_shared, a, estimate_size, estimate_angles, machine_params));
        }
    } else if (isa == "opencl") {
        // Work-group shapes (rows along z, the coherent axis), with and
        // without unrolling; the x-fastest volume; Li2018 (the one of the
        // three with a GPU mode in Halide 14).
        out.push_back(manual(Form::generic, {{"tile_rows", "32"}, {"tile_cols", "4"}}, true));
        const std::pair<const char *, const char *> tiles[] = {{"16", "4"},  {"64", "1"},  {"64", "4"}, {"8", "8"},
                                                               {"16", "16"}, {"128", "1"}, {"32", "8"}, {"256", "1"}};
        for (const auto &[r, c] : tiles) out.push_back(manual(Form::generic, {{"tile_rows", r}, {"tile_cols", c}}));
        for (const char *u : {"2", "4"})
            out.push_back(manual(Form::generic, {{"tile_rows", "32"}, {"tile_cols", "4"}, {"unroll", u}}));
        out.push_back(manual(Form::generic, {{"tile_rows", "64"}, {"tile_cols", "1"}, {"unroll", "2"}}));
        out.push_back(manual(Form::generic, {{"tile_rows", "32"}, {"tile_cols", "4"}, {"volume_layout", "x_fastest"}}));
        // A vector of rows per work-item (what a CPU device such as PoCL wants).
        const std::pair<const char *, const char *> vector_tiles[] = {
            {"8", "4"}, {"16", "1"}, {"32", "1"}, {"64", "1"}};
        for (const char *rays : {"8", "16"})
            for (const auto &[r, c] : vector_tiles)
                out.push_back(
                    manual(Form::generic, {{"tile_rows", r}, {"tile_cols", c}, {"rays_per_work_item", rays}}));
        out.push_back(automatic(Form::generic, "Li2018", estimate_size, estimate_angles, machine_params));
    } else {
        throw Error("--target must be avx2, avx512 or opencl, got '" + isa + "'");
    }
    return out;
}

std::map<std::string, std::string> generator_params(const Candidate &c, const std::string &model,
                                                    const std::string &beam) {
    if (model.rfind("gjp-", 0) != 0)
        throw Error("gjp tune tunes the GJP models (gjp-lin, gjp-spl), not '" + model + "'");
    std::map<std::string, std::string> p = c.params;
    p["kernel"] = model.substr(4);
    p["beam"] = beam;
    if (c.form == Form::column_shared) p["column_shared"] = "true";
    return p;
}

}  // namespace gjp::tune
