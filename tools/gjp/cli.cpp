#include "cli.h"

#include <cstdio>
#include <cstdlib>

#include "gjp/opencl_devices.h"

namespace gjp::cli {

Scene view_subset(const Scene &scene, int views) {
    if (views <= 0 || views >= int(scene.n_angles())) return scene;
    Scene s = scene;
    s.views.clear();
    for (int k = 0; k < views; k++) s.views.push_back(scene.views[size_t(int64_t(k) * scene.n_angles() / views)]);
    s.name = scene.name + " (" + std::to_string(views) + " of " + std::to_string(scene.n_angles()) + " views)";
    return s;
}

int exit_status = 0;

std::string shell_quote(const std::string &s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::string tool_script_path(const std::string &name, const char *env_override) {
    if (const char *env = env_override ? std::getenv(env_override) : nullptr) return env;
    std::string here = __FILE__;  // .../tools/gjp/cli.cpp
    for (int up = 0; up < 2; up++) {
        const size_t slash = here.find_last_of('/');
        here = slash == std::string::npos ? std::string(".") : here.substr(0, slash);
    }
    return here + "/" + name;
}

std::string find_python_with_matplotlib() {
    for (const char *candidate : {"/usr/bin/python3", "/usr/bin/env python3"}) {
        const std::string cmd = std::string(candidate) + " -c 'import matplotlib' >/dev/null 2>&1";
        if (std::system(cmd.c_str()) == 0) return candidate;
    }
    return "";
}

std::string shape_text(const std::array<int64_t, 3> &s) {
    return std::to_string(s[0]) + "x" + std::to_string(s[1]) + "x" + std::to_string(s[2]);
}

std::string choose_backend(const std::string &asked) {
    if (asked == "cpu") return asked;
    if (asked == "opencl") {
        require_opencl();
        return asked;
    }
    if (asked != "auto") throw Error("--backend must be cpu, opencl or auto, got '" + asked + "'");
    for (const OpenClDevice &d : opencl_devices())
        if (d.type == "GPU") return "opencl";
    std::fprintf(stderr, "gjp: backend auto: no OpenCL GPU found, using the CPU\n");
    return "cpu";
}

void SceneOptions::add_to(CLI::App *cmd) {
    cmd->add_option("--scene", scene_name, "benchmark scene S<N> (cone) or P<N> (parallel)");
    cmd->add_option("--geometry", geometry_file, "geometry file: 12 numbers per projection per line");
    cmd->add_option("--geometry-type", geometry_type, "cone_vec or parallel3d_vec");
    cmd->add_option("--detector-shape", detector_shape, "ROWS,COLS");
    cmd->add_option("--volume-shape", volume_shape, "NX,NY,NZ voxels");
    cmd->add_option("--voxel-size", voxel_size, "SX,SY,SZ mm (default 1)");
    cmd->add_option("--volume-offset", volume_offset, "OX,OY,OZ mm (default 0)");
}

Scene SceneOptions::build() const {
    Scene scene;
    if (!scene_name.empty()) {
        if (!geometry_file.empty()) throw Error("give either --scene or --geometry, not both");
        scene = named_scene(scene_name);
    } else {
        if (geometry_file.empty()) throw Error("no scene: give --scene S<N> or --geometry FILE");
        if (geometry_type.empty()) throw Error("--geometry needs --geometry-type cone_vec|parallel3d_vec");
        if (detector_shape.empty()) throw Error("--geometry needs --detector-shape ROWS,COLS");
        if (volume_shape.empty()) throw Error("--geometry needs --volume-shape NX,NY,NZ");
        scene.name = geometry_file;
        scene.beam = parse_beam_kind(geometry_type);
        scene.views = read_geometry_file(geometry_file);
        const auto det = parse_list<2, int64_t>(detector_shape, "--detector-shape");
        scene.detector = {det[0], det[1]};
    }
    if (!volume_shape.empty()) {
        const auto shape = parse_list<3, int64_t>(volume_shape, "--volume-shape");
        if (!scene_name.empty() && shape != scene.volume.shape)
            throw Error("--volume-shape " + shape_text(shape) + " does not match scene " + scene_name + " (" +
                        shape_text(scene.volume.shape) + ")");
        scene.volume.shape = shape;
    }
    if (!voxel_size.empty()) scene.volume.spacing = parse_list<3, double>(voxel_size, "--voxel-size");
    if (!volume_offset.empty()) scene.volume.offset = parse_list<3, double>(volume_offset, "--volume-offset");
    validate_scene(scene);
    return scene;
}

}  // namespace gjp::cli
