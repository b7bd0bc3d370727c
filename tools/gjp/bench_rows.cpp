#include "bench_rows.h"

#include <cmath>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/error.h"

namespace gjp::cli::bench {

using nlohmann::json;

// Rays per pixel of a model (pencil-2x2 casts four).
static double rays_per_pixel(const std::string &model) {
    return model == "pencil-2x2" ? 4.0 : 1.0;
}

void fill_speed(Row &r, const std::vector<double> &times, int64_t n_views, double ray_samples) {
    r.median_s = times[times.size() / 2];
    r.min_s = times.front();
    r.ms_median = 1e3 * r.median_s / double(n_views);
    r.ms_min = 1e3 * r.min_s / double(n_views);
    r.projections_per_s = double(n_views) / r.median_s;
    const double samples = ray_samples * rays_per_pixel(r.model);
    r.gsamples_per_s = samples / r.median_s * 1e-9;
    r.gbytes_per_s = 16.0 * samples / r.median_s * 1e-9;
}

void fill_error(Row &r, const Projections &truth, const Projections &p) {
    if (p.data.size() != truth.data.size()) throw Error(r.name + ": projection stack of the wrong size");
    const ProjectionErrors e = projection_errors(truth, p);
    r.per_projection = e.per_projection;
    r.rel_l2 = e.stack;
}

std::string markdown(const std::vector<Row> &rows) {
    std::string t =
        "| implementation | model | backend | form | variant | ms/projection (median) | ms/projection (min) "
        "| projections/s | G ray-samples/s | memory access GB/s | rel. l2 error vs analytic |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row &r : rows)
        t += "| " + r.implementation + " | " + r.model + " | " + r.backend + " | " + r.form + " | " + r.name + " | " +
             fmt("%.2f", r.ms_median) + " | " + fmt("%.2f", r.ms_min) + " | " + fmt("%.1f", r.projections_per_s) +
             " | " + fmt("%.3f", r.gsamples_per_s) + " | " + fmt("%.2f", r.gbytes_per_s) + " | " +
             fmt("%.5f", r.rel_l2) + " |\n";
    return t;
}

std::string csv(const std::vector<Row> &rows) {
    std::string t =
        "implementation,model,backend,form,variant,ms_per_projection_median,ms_per_projection_min,"
        "projections_per_s,g_ray_samples_per_s,memory_access_gb_per_s,rel_l2_vs_analytic\n";
    auto clean = [](std::string s) {
        for (char &c : s)
            if (c == ',') c = ';';
        return s;
    };
    for (const Row &r : rows)
        t += clean(r.implementation) + "," + r.model + "," + clean(r.backend) + "," + r.form + "," + r.name + "," +
             fmt("%.6g", r.ms_median) + "," + fmt("%.6g", r.ms_min) + "," + fmt("%.6g", r.projections_per_s) + "," +
             fmt("%.6g", r.gsamples_per_s) + "," + fmt("%.6g", r.gbytes_per_s) + "," + fmt("%.6g", r.rel_l2) + "\n";
    return t;
}

json row_json(const Row &r) {
    return {{"name", r.name},
            {"implementation", r.implementation},
            {"model", r.model},
            {"backend", r.backend},
            {"form", r.form},
            {"target", r.target},
            {"ms_per_projection_median", r.ms_median},
            {"ms_per_projection_min", r.ms_min},
            {"projections_per_s", r.projections_per_s},
            {"g_ray_samples_per_s", r.gsamples_per_s},
            {"memory_access_gb_per_s", r.gbytes_per_s},
            {"rel_l2_vs_analytic", std::isfinite(r.rel_l2) ? json(r.rel_l2) : json(nullptr)},
            {"rel_l2_per_projection", r.per_projection}};
}

}  // namespace gjp::cli::bench
