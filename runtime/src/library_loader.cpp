#include "gjp/library_loader.h"
#include "gjp/forward.h"
#include "gjp/volume_layout.h"

#include <HalideRuntime.h>
#include <dlfcn.h>

#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>

#include "gjp/error.h"

namespace fs = std::filesystem;

namespace gjp {

namespace {

struct Manifest {
    std::string function_name, shared_library, direction = "forward", schedule, autoscheduler;
    std::map<std::string, std::string> params;
};

std::string param(const Manifest &m, const std::string &key, const std::string &fallback) {
    const auto it = m.params.find(key);
    return it == m.params.end() ? fallback : it->second;
}

Manifest read_manifest(const std::string &path) {
    std::ifstream f(path);
    if (!f) throw Error("no manifest " + path + " (is this a directory written by gjp compile?)");
    nlohmann::json j;
    try {
        f >> j;
    } catch (const nlohmann::json::exception &e) {
        throw Error("manifest " + path + " is not valid JSON: " + e.what());
    }
    Manifest m;
    try {
        if (!j.is_object() || !j.contains("gjp_manifest"))
            throw Error("manifest " + path + " is not a gjp manifest (no \"gjp_manifest\" version)");
        if (j.at("gjp_manifest").get<int>() != kManifestVersion)
            throw Error("manifest " + path + " has version " + j.at("gjp_manifest").dump() + ", this runtime reads " +
                        std::to_string(kManifestVersion));
        m.function_name = j.at("function_name").get<std::string>();
        m.shared_library = j.value("shared_library", std::string());
        m.params = j.value("params", std::map<std::string, std::string>());
        m.autoscheduler = j.value("autoscheduler", std::string());
        if (j.contains("describe") && j["describe"].is_object())
            m.direction = j["describe"].value("direction", std::string("forward"));
    } catch (const nlohmann::json::exception &e) {
        throw Error("manifest " + path + ": " + e.what());
    }
    return m;
}

// What ForwardProjector::run and BackProjector::run pass: the generators'
// signatures (gjp_forward, gjp_backward).
struct ExpectedArgument {
    int kind, dimensions;
    halide_type_code_t code = halide_type_float;
};
const std::map<std::string, ExpectedArgument> &expected_arguments(Direction direction) {
    static const std::map<std::string, ExpectedArgument> forward = {
        {"volume", {halide_argument_kind_input_buffer, 3}},
        {"geometry", {halide_argument_kind_input_buffer, 2}},
        {"voxel_size_x", {halide_argument_kind_input_scalar, 0}},
        {"voxel_size_y", {halide_argument_kind_input_scalar, 0}},
        {"voxel_size_z", {halide_argument_kind_input_scalar, 0}},
        {"projection", {halide_argument_kind_output_buffer, 3}}};
    static const std::map<std::string, ExpectedArgument> backward = {
        {"projection", {halide_argument_kind_input_buffer, 3}},
        {"geometry", {halide_argument_kind_input_buffer, 2}},
        {"voxel_size_x", {halide_argument_kind_input_scalar, 0}},
        {"voxel_size_y", {halide_argument_kind_input_scalar, 0}},
        {"voxel_size_z", {halide_argument_kind_input_scalar, 0}},
        {"nx", {halide_argument_kind_input_scalar, 0, halide_type_int}},
        {"ny", {halide_argument_kind_input_scalar, 0, halide_type_int}},
        {"nz", {halide_argument_kind_input_scalar, 0, halide_type_int}},
        {"volume", {halide_argument_kind_output_buffer, 3}}};
    return direction == Direction::backward ? backward : forward;
}

void check_arguments(const halide_filter_metadata_t *md, const std::string &where, Direction direction) {
    if (!md) throw Error(where + ": the pipeline's metadata is null");
    const auto &expected = expected_arguments(direction);
    if (md->num_arguments != int(expected.size()))
        throw Error(where + ": the pipeline takes " + std::to_string(md->num_arguments) +
                    " arguments, the runtime passes " + std::to_string(expected.size()) +
                    (direction == Direction::backward ? " (projection, geometry, voxel_size_x/y/z, nx, ny, nz, volume)"
                                                      : " (volume, geometry, voxel_size_x/y/z, projection)"));
    for (int i = 0; i < md->num_arguments; i++) {
        const halide_filter_argument_t &a = md->arguments[i];
        // The volume's name says its layout (gjp/volume_layout.h); both are passed as "volume".
        VolumeLayout layout;
        const auto it = expected.find(volume_layout_of_argument(a.name, &layout) ? std::string("volume") : a.name);
        if (it == expected.end())
            throw Error(where + ": the pipeline has an unknown argument '" + std::string(a.name) + "'");
        const bool is_32bit = a.type.code == it->second.code && a.type.bits == 32 && a.type.lanes == 1;
        if (a.kind != it->second.kind || a.dimensions != it->second.dimensions || !is_32bit)
            throw Error(where + ": argument '" + std::string(a.name) + "' is kind " + std::to_string(a.kind) +
                        " with " + std::to_string(a.dimensions) + " dimensions of type code " +
                        std::to_string(a.type.code) + "/" + std::to_string(a.type.bits) +
                        " bits; the runtime passes kind " + std::to_string(it->second.kind) + " with " +
                        std::to_string(it->second.dimensions) + " dimensions of " +
                        (it->second.code == halide_type_int ? "int32" : "float32"));
    }
}

Variant describe(const Manifest &m, const std::string &where, int (*argv)(void **),
                 const halide_filter_metadata_t *(*metadata)()) {
    const std::optional<Direction> direction = kind_named<Direction>(m.direction);
    if (!direction) throw Error(where + ": direction '" + m.direction + "' is neither forward nor backward");
    check_arguments(metadata(), where, *direction);
    Variant v;
    v.name = m.function_name;
    const std::string kernel = param(m, "kernel", "lin");
    const std::optional<Model> model = kind_named<Model>("gjp-" + kernel);
    if (!model) throw Error(where + ": kernel '" + kernel + "' is not lin or spl");
    v.model = *model;
    v.beam = parse_beam_kind(param(m, "beam", "cone"));
    v.target = metadata()->target;
    v.isa = instruction_set_of(v.target);
    v.backend = v.target.find("opencl") != std::string::npos ? Backend::opencl : Backend::cpu;
    const bool column_shared = param(m, "column_shared", "false") == "true";
    v.form = column_shared ? Form::column_shared : Form::generic;
    if (column_shared && *direction == Direction::forward) {
        const std::string block = param(m, "plane_block", "8");
        try {
            v.plane_block = std::stoi(block);
        } catch (const std::exception &) {
            throw Error(where + ": plane_block '" + block + "' is not a number");
        }
        if (v.plane_block != 0 && (v.plane_block < 2 || v.plane_block > 8))
            throw Error(where + ": plane_block " + block + " is outside 0, 2 .. 8");
    }
    v.schedule = !m.autoscheduler.empty()       ? m.autoscheduler
                 : v.backend == Backend::opencl ? "opencl"
                 : column_shared                ? "cpu_simd_column_shared"
                                                : "cpu_simd";
    if (*direction == Direction::backward) v.schedule += "_backward";
    v.direction = *direction;
    v.argv = argv;
    v.metadata = metadata;
    const std::string axes = param(m, "driving_axes", "xyz");
    v.may_drive = {false, false, false};
    for (char c : axes) {
        const size_t k = std::string("xyz").find(c);
        if (k == std::string::npos)
            throw Error(where + ": driving_axes '" + axes + "' names an axis other than x, y, z");
        v.may_drive[k] = true;
    }
    return v;
}

}  // namespace

Variant linked_variant(const std::string &manifest_path, int (*argv)(void **),
                       const halide_filter_metadata_t *(*metadata)()) {
    const Manifest m = read_manifest(manifest_path);
    return describe(m, manifest_path, argv, metadata);
}

const Variant &load_library(const std::string &dir) {
    static std::mutex mutex;
    static std::deque<Variant> loaded;  // stable addresses
    static std::map<std::string, const Variant *> by_dir;
    std::lock_guard<std::mutex> lock(mutex);
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(fs::absolute(dir), ec);
    if (!fs::is_directory(canonical)) throw Error("library directory '" + dir + "' does not exist");
    const auto known = by_dir.find(canonical.string());
    if (known != by_dir.end()) return *known->second;

    const std::string manifest_path = (canonical / "manifest.json").string();
    const Manifest m = read_manifest(manifest_path);
    if (m.shared_library.empty()) throw Error("manifest " + manifest_path + " names no shared_library");
    const std::string so = (canonical / m.shared_library).string();
    if (!fs::exists(so)) throw Error("the shared library " + so + " named by " + manifest_path + " does not exist");
    // RTLD_LOCAL: each library keeps its own Halide runtime to itself.
    void *handle = dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) throw Error("cannot load " + so + ": " + dlerror());
    auto argv = reinterpret_cast<int (*)(void **)>(dlsym(handle, (m.function_name + "_argv").c_str()));
    auto metadata =
        reinterpret_cast<const halide_filter_metadata_t *(*)()>(dlsym(handle, (m.function_name + "_metadata").c_str()));
    if (!argv || !metadata) {
        dlclose(handle);
        throw Error(so + " has no " + m.function_name + "_argv or " + m.function_name +
                    "_metadata (the manifest's function_name does not match the library)");
    }
    // Its own runtime reports errors to the runtime's Error, not by abort().
    using SetErrorHandler = halide_error_handler_t (*)(halide_error_handler_t);
    if (auto set_handler = reinterpret_cast<SetErrorHandler>(dlsym(handle, "halide_set_error_handler")))
        set_handler(record_halide_error);
    try {
        loaded.push_back(describe(m, so, argv, metadata));
    } catch (...) {
        dlclose(handle);
        throw;
    }
    by_dir[canonical.string()] = &loaded.back();
    return loaded.back();
}

}  // namespace gjp
