// gjp analytic: exact projections of the modified Shepp-Logan phantom.
// gjp error: relative l2 error of projection files against a reference (the
// analytic projections), per projection and overall; CSV and a plot of error
// against projection angle (Dittmann 2016, Fig. 7) by tools/plot_error_vs_angle.py.
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "gjp/analytic.h"
#include "gjp/cross_validation.h"
#include "gjp/image_io.h"

namespace gjp::cli {

namespace {

struct AnalyticOptions {
    SceneOptions scene;
    int subpixels = 8;
    std::string out, rows_out;
};

void run_analytic(const AnalyticOptions &o) {
    const Scene scene = o.scene.build();
    const auto t0 = std::chrono::steady_clock::now();
    const Projections p = analytic_projections(scene, o.subpixels);
    const double s = seconds_since(t0);
    write_projections(o.out, p);
    if (!o.rows_out.empty()) write_geometry_rows(o.rows_out, scene);
    std::fprintf(stderr, "analytic: %lld projections of %lldx%lld, %dx%d rays per pixel, in %.2f s -> %s\n",
                 (long long)p.n_angles, (long long)p.rows, (long long)p.cols, o.subpixels, o.subpixels, s,
                 o.out.c_str());
}

struct ErrorOptions {
    SceneOptions scene;
    std::string reference, shape, csv, plot, title;
    std::vector<std::string> tests, labels;
    bool per_projection = false;
};

std::string stack_shape(const Projections &p) {
    return std::to_string(p.n_angles) + "x" + std::to_string(p.rows) + "x" + std::to_string(p.cols) +
           " (projections x rows x cols)";
}

std::string base_name(const std::string &path) {
    const size_t slash = path.find_last_of('/');
    std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    const size_t dot = name.find_last_of('.');
    return dot == std::string::npos || dot == 0 ? name : name.substr(0, dot);
}

struct ModelError {
    std::string label, file;
    std::vector<double> per_projection;
    double mean = 0.0, max = 0.0, stack = 0.0;
    int64_t worst = 0;
};

ModelError relative_errors(const Projections &ref, const Projections &test) {
    ModelError m;
    const ProjectionErrors e = projection_errors(ref, test);
    m.per_projection = e.per_projection;
    m.stack = e.stack;
    for (size_t k = 0; k < m.per_projection.size(); k++) {
        const double ek = m.per_projection[k];
        m.mean += ek;
        if (ek > m.max || k == 0 || std::isnan(ek)) {
            m.max = ek;
            m.worst = int64_t(k);
        }
    }
    m.mean /= double(ref.n_angles);
    return m;
}

// Projection angles in degrees, when a scene is given: 360 k / n for the
// (circular) benchmark scenes; for a geometry file, the azimuth of the source
// (cone) or of the ray direction (parallel) about z, in the convention of
// circular_cone_rows / circular_parallel_rows.
std::vector<double> projection_angles(const Scene &scene, bool named) {
    std::vector<double> angles;
    const int64_t n = scene.n_angles();
    for (int64_t k = 0; k < n; k++) {
        if (named) {
            angles.push_back(360.0 * double(k) / double(n));
            continue;
        }
        const GeometryRow &g = scene.views[size_t(k)];
        // cone: src = (sin t, -cos t) SOD; parallel: ray = (-sin t, cos t).
        const double t = scene.beam == BeamKind::cone ? std::atan2(g[0], -g[1]) : std::atan2(-g[0], g[1]);
        double deg = t * 180.0 / M_PI;
        if (deg < 0.0) deg += 360.0;
        if (deg >= 360.0) deg -= 360.0;
        angles.push_back(deg);
    }
    return angles;
}

void write_csv(const std::string &path, const std::vector<ModelError> &models, const std::vector<double> &angles) {
    std::ostringstream f;
    f << "index,angle_deg";
    for (const ModelError &m : models) {
        std::string label = m.label;
        for (char &c : label)
            if (c == ',' || c == '"' || c == '\n') c = ' ';
        f << "," << label;
    }
    f << "\n";
    char num[64];
    for (size_t k = 0; k < models[0].per_projection.size(); k++) {
        f << k << ",";
        if (!angles.empty()) {
            std::snprintf(num, sizeof num, "%.6f", angles[k]);
            f << num;
        }
        for (const ModelError &m : models) {
            std::snprintf(num, sizeof num, "%.9e", m.per_projection[k]);
            f << "," << num;
        }
        f << "\n";
    }
    write_text_file(path, f.str());
}

void run_error(const ErrorOptions &o) {
    if (!o.labels.empty() && o.labels.size() != o.tests.size())
        throw Error("--label given " + std::to_string(o.labels.size()) + " times for " +
                    std::to_string(o.tests.size()) + " --test files: give one label per test, or none");
    std::array<int64_t, 3> shape{0, 0, 0};
    if (!o.shape.empty()) shape = parse_list<3, int64_t>(o.shape, "--shape");
    const Projections ref = read_projections(o.reference, shape);
    if (ref.n_angles <= 0 || ref.rows <= 0 || ref.cols <= 0)
        throw Error("reference '" + o.reference + "' holds no projections");

    std::vector<double> angles;
    const bool have_scene = !o.scene.scene_name.empty() || !o.scene.geometry_file.empty();
    if (have_scene) {
        const Scene scene = o.scene.build();
        if (scene.n_angles() != ref.n_angles || scene.detector.rows != ref.rows || scene.detector.cols != ref.cols)
            throw Error("scene " + scene.name + " has " + std::to_string(scene.n_angles()) + " projections of " +
                        std::to_string(scene.detector.rows) + "x" + std::to_string(scene.detector.cols) +
                        ", but reference '" + o.reference + "' is " + stack_shape(ref));
        angles = projection_angles(scene, !o.scene.scene_name.empty());
    }

    std::vector<ModelError> models;
    for (size_t i = 0; i < o.tests.size(); i++) {
        const Projections test = read_projections(o.tests[i], shape);
        if (test.n_angles != ref.n_angles || test.rows != ref.rows || test.cols != ref.cols)
            throw Error("shapes differ: reference '" + o.reference + "' is " + stack_shape(ref) + ", test '" +
                        o.tests[i] + "' is " + stack_shape(test));
        ModelError m = relative_errors(ref, test);
        m.label = o.labels.empty() ? base_name(o.tests[i]) : o.labels[i];
        m.file = o.tests[i];
        models.push_back(std::move(m));
    }

    std::printf("relative l2 error against %s (%s)\n", o.reference.c_str(), stack_shape(ref).c_str());
    if (o.per_projection)
        for (const ModelError &m : models)
            for (size_t k = 0; k < m.per_projection.size(); k++) {
                if (angles.empty()) std::printf("  %s projection %zu: %.4e\n", m.label.c_str(), k, m.per_projection[k]);
                else
                    std::printf("  %s projection %zu (%.2f deg): %.4e\n", m.label.c_str(), k, angles[k],
                                m.per_projection[k]);
            }
    std::printf("%-20s %12s %12s %-22s %12s\n", "model", "mean", "max", "(worst projection)", "whole stack");
    for (const ModelError &m : models) {
        char where[64];
        if (angles.empty()) std::snprintf(where, sizeof where, "(%lld)", (long long)m.worst);
        else std::snprintf(where, sizeof where, "(%lld, %.1f deg)", (long long)m.worst, angles[size_t(m.worst)]);
        std::printf("%-20s %12.4e %12.4e %-22s %12.4e\n", m.label.c_str(), m.mean, m.max, where, m.stack);
    }

    std::string csv = o.csv;
    std::string tmp_csv;
    if (csv.empty() && !o.plot.empty()) {
        char name[] = "/tmp/gjp-error-XXXXXX.csv";
        const int fd = mkstemps(name, 4);
        if (fd < 0) throw Error("cannot create a temporary CSV file for the plot");
        close(fd);
        tmp_csv = csv = name;
    }
    if (!csv.empty()) {
        write_csv(csv, models, angles);
        if (!o.csv.empty()) std::fprintf(stderr, "wrote per-projection errors to %s\n", csv.c_str());
    }
    if (!o.plot.empty()) {
        const std::string title = o.title.empty() ? "relative l2 error against " + base_name(o.reference) : o.title;
        bool made = false;
        try {
            made = run_plot_script("plot_error_vs_angle.py", {csv, o.plot, title}, "GJP_PLOT_SCRIPT");
        } catch (...) {
            if (!tmp_csv.empty()) std::remove(tmp_csv.c_str());
            throw;
        }
        if (made) std::fprintf(stderr, "wrote plot to %s\n", o.plot.c_str());
    }
    if (!tmp_csv.empty()) std::remove(tmp_csv.c_str());
}

}  // namespace

void register_analytic(CLI::App &app) {
    {
        auto o = std::make_shared<AnalyticOptions>();
        auto *cmd = app.add_subcommand(
            "analytic", "exact projections (line integrals) of the modified Shepp-Logan phantom of the scene's volume");
        o->scene.add_to(cmd);
        cmd->add_option("--subpixels", o->subpixels, "K: each pixel averages K x K rays (default 8)");
        cmd->add_option("--out", o->out, "projection file (.raw, .tif, .exr)")->required();
        cmd->add_option("--rows-out", o->rows_out,
                        "also write the scene's geometry rows (12 numbers per view, mm) to this file, for other codes");
        cmd->callback([o] { run_analytic(*o); });
    }
    {
        auto o = std::make_shared<ErrorOptions>();
        auto *cmd = app.add_subcommand(
            "error", "relative l2 error per projection of projection files against a reference (e.g. gjp analytic)");
        cmd->add_option("--reference", o->reference, "reference projections (e.g. from gjp analytic)")->required();
        cmd->add_option("--test", o->tests, "projections to measure (repeatable: one line each in the plot)")
            ->required()
            ->take_all();
        cmd->add_option("--label", o->labels, "name of each --test in the table, CSV and plot (repeatable)")
            ->take_all();
        cmd->add_option("--shape", o->shape, "N_ANGLES,ROWS,COLS (required for .raw)");
        o->scene.add_to(cmd);
        cmd->add_option("--csv", o->csv, "CSV file: index, angle in degrees (with a scene), error per model");
        cmd->add_option("--plot", o->plot, "PNG plot of error against projection angle (python3 + matplotlib)");
        cmd->add_option("--title", o->title, "title of the plot");
        cmd->add_flag("--per-projection", o->per_projection, "also print every projection's error");
        cmd->callback([o] { run_error(*o); });
    }
}

}  // namespace gjp::cli
