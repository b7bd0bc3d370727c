#include "gjp/scene_file.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "gjp/error.h"
#include "gjp/registry.h"

namespace gjp {

namespace {

using nlohmann::json;

// Reads one JSON value with messages that name the file and the JSON path.
class Reader {
public:
    explicit Reader(std::string source) : source_(std::move(source)) {}

    [[noreturn]] void fail(const std::string &path, const std::string &what) const {
        throw Error(source_ + ": " + (path.empty() ? std::string() : path + ": ") + what);
    }

    // Only the keys the format knows: a typo is an error, not a silent default.
    void only_keys(const json &object, const std::string &path, const std::set<std::string> &known) const {
        for (auto it = object.begin(); it != object.end(); ++it)
            if (!known.count(it.key())) {
                std::string list;
                for (const std::string &k : known) list += (list.empty() ? "" : ", ") + k;
                fail(join(path, it.key()), "unknown key (expected one of: " + list + ")");
            }
    }

    const json &required(const json &object, const std::string &path, const std::string &key) const {
        if (!object.contains(key)) fail(path, "missing required key \"" + key + "\"");
        return object.at(key);
    }

    const json &object(const json &value, const std::string &path) const {
        if (!value.is_object()) fail(path, "must be a JSON object, got " + std::string(value.type_name()));
        return value;
    }

    double number(const json &value, const std::string &path) const {
        if (!value.is_number()) fail(path, "must be a number, got " + std::string(value.type_name()));
        return value.get<double>();  // finite: the JSON reader refuses numbers past the double range
    }

    double positive(const json &value, const std::string &path) const {
        const double v = number(value, path);
        if (v <= 0.0) fail(path, "must be positive, got " + value.dump());
        return v;
    }

    int64_t count(const json &value, const std::string &path) const {
        if (!value.is_number_integer() || value.get<int64_t>() <= 0)
            fail(path, "must be a positive integer, got " + value.dump());
        return value.get<int64_t>();
    }

    std::string string(const json &value, const std::string &path) const {
        if (!value.is_string()) fail(path, "must be a string, got " + std::string(value.type_name()));
        return value.get<std::string>();
    }

    std::string one_of(const json &value, const std::string &path, const std::set<std::string> &allowed) const {
        const std::string s = string(value, path);
        if (!allowed.count(s)) {
            std::string list;
            for (const std::string &a : allowed) list += (list.empty() ? "" : ", ") + a;
            fail(path, "'" + s + "' is not one of: " + list);
        }
        return s;
    }

    template <size_t N, typename F>
    auto array(const json &value, const std::string &path, F element) const {
        if (!value.is_array() || value.size() != N)
            fail(path, "must be an array of " + std::to_string(N) + " numbers, got " + value.dump());
        std::array<decltype(element(value[0], path)), N> out{};
        for (size_t k = 0; k < N; k++) out[k] = element(value[k], path + "[" + std::to_string(k) + "]");
        return out;
    }

    std::vector<std::string> strings(const json &value, const std::string &path,
                                     const std::set<std::string> &allowed) const {
        if (!value.is_array() || value.empty()) fail(path, "must be a non-empty array of strings");
        std::vector<std::string> out;
        for (size_t k = 0; k < value.size(); k++) {
            const std::string s = one_of(value[k], path + "[" + std::to_string(k) + "]", allowed);
            for (const std::string &seen : out)
                if (seen == s) fail(path, "'" + s + "' is listed twice");
            out.push_back(s);
        }
        return out;
    }

    static std::string join(const std::string &path, const std::string &key) {
        return path.empty() ? key : path + "." + key;
    }

private:
    std::string source_;
};

void read_volume(const Reader &r, const json &v, VolumeGrid &grid) {
    r.object(v, "volume");
    r.only_keys(v, "volume", {"shape", "spacing", "offset"});
    auto count = [&](const json &x, const std::string &p) { return r.count(x, p); };
    auto positive = [&](const json &x, const std::string &p) { return r.positive(x, p); };
    auto number = [&](const json &x, const std::string &p) { return r.number(x, p); };
    grid.shape = r.array<3>(r.required(v, "volume", "shape"), "volume.shape", count);
    if (v.contains("spacing")) grid.spacing = r.array<3>(v["spacing"], "volume.spacing", positive);
    if (v.contains("offset")) grid.offset = r.array<3>(v["offset"], "volume.offset", number);
}

std::vector<GeometryRow> inline_rows(const Reader &r, const json &rows) {
    if (!rows.is_array() || rows.empty()) r.fail("geometry.rows", "must be a non-empty array of rows of 12 numbers");
    std::vector<GeometryRow> out;
    for (size_t k = 0; k < rows.size(); k++) {
        const std::string p = "geometry.rows[" + std::to_string(k) + "]";
        if (!rows[k].is_array() || rows[k].size() != 12)
            r.fail(p, "must be an array of 12 numbers (source or ray, d, u, v), got " + rows[k].dump());
        GeometryRow g{};
        for (size_t i = 0; i < 12; i++) g[i] = r.number(rows[k][i], p + "[" + std::to_string(i) + "]");
        out.push_back(g);
    }
    return out;
}

void read_geometry(const Reader &r, const json &g, const std::string &base_dir, Scene &scene) {
    r.object(g, "geometry");
    const std::string type = r.one_of(r.required(g, "geometry", "type"), "geometry.type",
                                      {"cone_vec", "parallel3d_vec", "circular_cone", "circular_parallel"});
    if (type == "cone_vec" || type == "parallel3d_vec") {
        r.only_keys(g, "geometry", {"type", "rows", "file"});
        scene.beam = parse_beam_kind(type);
        if (g.contains("rows") == g.contains("file"))
            r.fail("geometry", "give the projections either inline (\"rows\") or in a file (\"file\"), exactly one");
        if (g.contains("rows")) {
            scene.views = inline_rows(r, g["rows"]);
        } else {
            std::filesystem::path file = r.string(g["file"], "geometry.file");
            if (file.is_relative()) file = std::filesystem::path(base_dir) / file;
            scene.views = read_geometry_file(file.string());
        }
        return;
    }
    // Circular scans about z (docs/conventions.md), converted to vector rows.
    const bool cone = type == "circular_cone";
    if (cone)
        r.only_keys(g, "geometry",
                    {"type", "n_angles", "arc_degrees", "source_origin_mm", "source_detector_mm", "pixel_size_mm"});
    else r.only_keys(g, "geometry", {"type", "n_angles", "arc_degrees", "pixel_size_mm"});
    const int64_t n = r.count(r.required(g, "geometry", "n_angles"), "geometry.n_angles");
    const double arc = g.contains("arc_degrees") ? r.number(g["arc_degrees"], "geometry.arc_degrees") : 360.0;
    auto positive = [&](const json &x, const std::string &p) { return r.positive(x, p); };
    const auto pixel = r.array<2>(r.required(g, "geometry", "pixel_size_mm"), "geometry.pixel_size_mm", positive);
    if (cone) {
        const double sod = r.positive(r.required(g, "geometry", "source_origin_mm"), "geometry.source_origin_mm");
        const double sdd = r.positive(r.required(g, "geometry", "source_detector_mm"), "geometry.source_detector_mm");
        scene.beam = BeamKind::cone;
        scene.views = circular_cone_rows(sod, sdd, pixel[0], pixel[1], n, arc);
    } else {
        scene.beam = BeamKind::parallel;
        scene.views = circular_parallel_rows(pixel[0], pixel[1], n, arc);
    }
}

}  // namespace

SceneFile parse_scene_json(const std::string &text, const std::string &source, const std::string &base_dir) {
    const Reader r(source);
    json j;
    try {
        j = json::parse(text);
    } catch (const json::exception &e) {  // syntax, or a number past the double range
        r.fail("", std::string("not valid JSON: ") + e.what());
    }
    r.object(j, "");
    r.only_keys(j, "", {"name", "geometry", "volume", "detector", "model", "directions", "targets", "$schema"});
    SceneFile out;
    Scene &scene = out.scene;
    scene.name = j.contains("name") ? r.string(j["name"], "name") : std::filesystem::path(source).stem().string();
    read_geometry(r, r.required(j, "", "geometry"), base_dir, scene);
    read_volume(r, r.required(j, "", "volume"), scene.volume);
    const json &d = r.object(r.required(j, "", "detector"), "detector");
    r.only_keys(d, "detector", {"rows", "cols"});
    scene.detector.rows = r.count(r.required(d, "detector", "rows"), "detector.rows");
    scene.detector.cols = r.count(r.required(d, "detector", "cols"), "detector.cols");
    if (j.contains("model")) out.model = parse_kind<Model>(r.one_of(j["model"], "model", {"gjp-lin", "gjp-spl"}));
    if (j.contains("directions")) {
        out.directions.clear();
        for (const std::string &d : r.strings(j["directions"], "directions", {"forward", "backward"}))
            out.directions.push_back(parse_kind<Direction>(d));
    }
    if (j.contains("targets")) out.targets = r.strings(j["targets"], "targets", {"host", "host-opencl"});
    try {
        validate_scene(scene);
    } catch (const Error &e) {
        r.fail("", e.what());
    }
    return out;
}

SceneFile read_scene_file(const std::string &path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw Error("cannot open scene file '" + path + "': " + std::strerror(errno));
    std::ostringstream text;
    text << f.rdbuf();
    if (f.bad()) throw Error("cannot read scene file '" + path + "'");
    return parse_scene_json(text.str(), path, std::filesystem::path(path).parent_path().string());
}

}  // namespace gjp
