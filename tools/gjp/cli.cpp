#include "cli.h"

#include <cstdio>

#include "gjp/opencl_devices.h"

namespace gjp::cli {

int exit_status = 0;

std::string shape_text(const std::array<int64_t, 3> &s) {
    return std::to_string(s[0]) + "x" + std::to_string(s[1]) + "x" + std::to_string(s[2]);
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

// auto: OpenCL where a GPU is there to run it, else the CPU-SIMD pipeline
// (on a CPU, the CPU-SIMD schedule is faster than OpenCL through PoCL).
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

}  // namespace gjp::cli
