#pragma once
// gjp bench's report: one row per implementation, its speed and its error
// against the analytic projections, as Markdown, CSV and JSON.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gjp/arrays.h"
#include "gjp/scene.h"

namespace gjp::cli::bench {

// One line of the report.
struct Row {
    std::string name;            // variant name, plain_loop_gjp_lin, rtk_joseph
    std::string implementation;  // halide, plain C++, RTK
    std::string model, backend, form, target;
    double median_s = 0, min_s = 0;  // per run of all timed views
    double ms_median = 0, ms_min = 0, projections_per_s = 0, gsamples_per_s = 0, gbytes_per_s = 0;
    double rel_l2 = NAN;
    std::vector<double> per_projection;
};

// Fills the speed columns from sorted run times (seconds per run of n_views)
// and the ray-samples of one run. Every ray-sample reads four voxels (GJP:
// the Eq. 15 neighbours; pencil: the slab's four cells) of 4 bytes: the
// paper's memory access rate.
void fill_speed(Row &r, const std::vector<double> &times, int64_t n_views, double ray_samples);
// The relative l2 error against the truth, per projection and over all.
void fill_error(Row &r, const Projections &truth, const Projections &p);

std::string markdown(const std::vector<Row> &rows);
std::string csv(const std::vector<Row> &rows);
nlohmann::json row_json(const Row &r);

}  // namespace gjp::cli::bench
