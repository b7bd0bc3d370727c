#include "gjp/scene.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "gjp/error.h"
#include "vec3.h"

namespace gjp {

namespace {

using namespace vec3;

Vec3 row_part(const GeometryRow &g, int first) {
    return {g[first], g[first + 1], g[first + 2]};
}

std::string view_label(size_t k) {
    return "projection " + std::to_string(k);
}

}  // namespace

const char *to_string(BeamKind beam) {
    return beam == BeamKind::cone ? "cone_vec" : "parallel3d_vec";
}

BeamKind parse_beam_kind(const std::string &type) {
    if (type == "cone_vec" || type == "cone") return BeamKind::cone;
    if (type == "parallel3d_vec" || type == "parallel") return BeamKind::parallel;
    throw Error("unknown geometry type '" + type + "' (expected cone_vec or parallel3d_vec)");
}

std::array<double, 3> VolumeGrid::voxel_centre(double ix, double iy, double iz) const {
    const double i[3] = {ix, iy, iz};
    std::array<double, 3> p{};
    for (int k = 0; k < 3; k++) p[k] = (i[k] - 0.5 * double(shape[k] - 1)) * spacing[k] + offset[k];
    return p;
}

std::array<double, 3> VolumeGrid::to_grid(const std::array<double, 3> &w) const {
    std::array<double, 3> g{};
    for (int k = 0; k < 3; k++) g[k] = (w[k] - offset[k]) / spacing[k] + 0.5 * double(shape[k] - 1);
    return g;
}

std::array<double, 3> Scene::pixel_centre(int64_t angle, double row, double col) const {
    const GeometryRow &g = views.at(size_t(angle));
    const double a = col - 0.5 * double(detector.cols - 1), b = row - 0.5 * double(detector.rows - 1);
    return {g[3] + a * g[6] + b * g[9], g[4] + a * g[7] + b * g[10], g[5] + a * g[8] + b * g[11]};
}

std::vector<GeometryRow> circular_cone_rows(double sod, double sdd, double du, double dv, int64_t n_angles,
                                            double arc_degrees) {
    const double odd = sdd - sod;
    std::vector<GeometryRow> rows;
    for (int64_t k = 0; k < n_angles; k++) {
        const double t = double(k) * arc_degrees / double(n_angles) * M_PI / 180.0;
        const double s = std::sin(t), c = std::cos(t);
        rows.push_back({s * sod, -c * sod, 0.0, -s * odd, c * odd, 0.0, c * du, s * du, 0.0, 0.0, 0.0, dv});
    }
    return rows;
}

std::vector<GeometryRow> circular_parallel_rows(double du, double dv, int64_t n_angles, double arc_degrees) {
    std::vector<GeometryRow> rows;
    for (int64_t k = 0; k < n_angles; k++) {
        const double t = double(k) * arc_degrees / double(n_angles) * M_PI / 180.0;
        const double s = std::sin(t), c = std::cos(t);
        rows.push_back({-s, c, 0.0, 0.0, 0.0, 0.0, c * du, s * du, 0.0, 0.0, 0.0, dv});
    }
    return rows;
}

Scene relabel_axes(const Scene &scene, const AxisOrder &order) {
    if (order.is_identity()) return scene;
    Scene out = scene;
    out.volume.shape = order.to_pipeline(scene.volume.shape);
    out.volume.spacing = order.to_pipeline(scene.volume.spacing);
    out.volume.offset = order.to_pipeline(scene.volume.offset);
    if (scene.weight_centre) out.weight_centre = order.to_pipeline(*scene.weight_centre);
    for (size_t v = 0; v < scene.views.size(); v++)
        for (size_t part = 0; part < 12; part += 3) {
            const GeometryRow &g = scene.views[v];
            const std::array<double, 3> p = order.to_pipeline(std::array<double, 3>{g[part], g[part + 1], g[part + 2]});
            for (size_t k = 0; k < 3; k++) out.views[v][part + k] = p[k];
        }
    return out;
}

std::string to_string(const AxisOrder &order) {
    std::string s;
    for (int k = 0; k < 3; k++) s += std::string(k ? ", " : "") + "xyz"[order.world[size_t(k)]];
    return s;
}

bool is_scene_name(const std::string &name) {
    if (name.size() < 2 || (name[0] != 'S' && name[0] != 'P')) return false;
    for (size_t i = 1; i < name.size(); i++)
        if (!std::isdigit(static_cast<unsigned char>(name[i]))) return false;
    return name.size() <= 6;
}

Scene named_scene(const std::string &name) {
    if (!is_scene_name(name))
        throw Error("unknown scene '" + name +
                    "' (expected S<N> for the cone-beam benchmark scene "
                    "or P<N> for its parallel-beam twin, e.g. S128)");
    const int64_t n = std::stoll(name.substr(1));
    if (n < 2 || n > 4096) throw Error("scene '" + name + "': N must be in 2 .. 4096");
    Scene s;
    s.name = name;
    s.volume.shape = {n, n, n};
    s.detector = {n, n};
    const double half_angle = 5.0 * M_PI / 180.0;
    if (name[0] == 'S') {
        // docs/conventions.md: 10 degree full cone, the volume's half width seen at 5 degrees.
        const double sod = 0.5 * double(n) / std::sin(half_angle), sdd = 2.0 * sod;
        const double du = 2.0 * sdd * std::tan(half_angle) / double(n);
        s.beam = BeamKind::cone;
        s.views = circular_cone_rows(sod, sdd, du, du, 360);
    } else {
        s.beam = BeamKind::parallel;
        s.views = circular_parallel_rows(1.0, 1.0, 360);
    }
    return s;
}

std::vector<GeometryRow> parse_geometry_text(const std::string &text, const std::string &source) {
    std::vector<GeometryRow> rows;
    std::istringstream in(text);
    std::string line;
    for (int64_t line_no = 1; std::getline(in, line); line_no++) {
        const size_t first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos || line[first] == '#') continue;
        std::istringstream fields(line);
        std::vector<double> values;
        std::string token;
        while (fields >> token) {
            size_t used = 0;
            double v = 0.0;
            try {
                v = std::stod(token, &used);
            } catch (const std::exception &) {
                used = 0;
            }
            if (used != token.size())
                throw Error(source + ": line " + std::to_string(line_no) + ": '" + token + "' is not a number");
            if (!std::isfinite(v))
                throw Error(source + ": line " + std::to_string(line_no) + ": " + token +
                            " is not finite (NaN or Inf in geometry)");
            values.push_back(v);
        }
        if (values.size() != 12)
            throw Error(source + ": line " + std::to_string(line_no) + " has " + std::to_string(values.size()) +
                        " numbers, expected 12 per projection");
        GeometryRow g;
        std::copy(values.begin(), values.end(), g.begin());
        rows.push_back(g);
    }
    if (rows.empty()) throw Error(source + ": no geometry rows (expected 12 numbers per line)");
    return rows;
}

std::vector<GeometryRow> read_geometry_file(const std::string &path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw Error("cannot open geometry file '" + path + "': " + std::strerror(errno));
    std::ostringstream text;
    text << f.rdbuf();
    if (f.bad()) throw Error("cannot read geometry file '" + path + "'");
    return parse_geometry_text(text.str(), path);
}

void validate_scene(const Scene &scene) {
    const VolumeGrid &v = scene.volume;
    for (int k = 0; k < 3; k++) {
        const char axis = "xyz"[k];
        if (v.shape[k] <= 0)
            throw Error(std::string("volume shape along ") + axis + " must be positive, got " +
                        std::to_string(v.shape[k]));
        if (!std::isfinite(v.spacing[k]) || v.spacing[k] <= 0.0)
            throw Error(std::string("voxel size along ") + axis + " must be positive and finite");
        if (!std::isfinite(v.offset[k])) throw Error(std::string("volume offset along ") + axis + " is not finite");
    }
    if (scene.detector.rows <= 0 || scene.detector.cols <= 0)
        throw Error("detector shape must be positive, got " + std::to_string(scene.detector.rows) + "x" +
                    std::to_string(scene.detector.cols));
    if (scene.views.empty()) throw Error("the scene has no projections");
    for (size_t k = 0; k < scene.views.size(); k++) {
        const GeometryRow &g = scene.views[k];
        for (double x : g)
            if (!std::isfinite(x)) throw Error(view_label(k) + ": NaN or Inf in geometry row");
        const Vec3 first = row_part(g, 0), d = row_part(g, 3), u = row_part(g, 6), w = row_part(g, 9);
        if (norm(u) == 0.0) throw Error(view_label(k) + ": zero-length u (detector column step)");
        if (norm(w) == 0.0) throw Error(view_label(k) + ": zero-length v (detector row step)");
        const Vec3 n = cross(u, w);
        const double area = norm(n);
        if (area <= 1e-12 * norm(u) * norm(w))
            throw Error(view_label(k) + ": u and v are parallel (degenerate detector)");
        if (scene.beam == BeamKind::parallel) {
            if (norm(first) == 0.0) throw Error(view_label(k) + ": zero-length ray direction");
            if (std::abs(dot(first, n)) <= 1e-9 * norm(first) * area)
                throw Error(view_label(k) + ": the ray direction lies in the detector plane");
        } else {
            // A source on the detector plane makes zero-length rays (a pixel on
            // the source) or rays lying in the plane.
            const Vec3 sd = {d[0] - first[0], d[1] - first[1], d[2] - first[2]};
            if (std::abs(dot(sd, n)) <= 1e-9 * std::max(norm(sd), 1e-300) * area)
                throw Error(view_label(k) + ": the source lies on the detector plane (zero-length rays)");
        }
    }
}

}  // namespace gjp
