#include "scene_compiler.h"

#include <cstring>
#include <filesystem>
#include <fstream>

#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/registry.h"
#include "gjp/scene_analysis.h"

namespace fs = std::filesystem;

namespace gjp {

namespace {

std::string beam_word(BeamKind beam) {
    return beam == BeamKind::cone ? "cone" : "parallel";
}

std::string c_name(const std::string &text) {
    std::string out;
    for (char c : text) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    return out;
}

// The tuner's entry for this scene class, target and model, or null.
nlohmann::json tuned_entry(const std::string &file, const std::string &cls, const std::string &target,
                           const std::string &model) {
    std::ifstream f(file);
    if (!f) return nullptr;  // no tuning yet: the defaults
    nlohmann::json j;
    try {
        f >> j;
        for (const nlohmann::json &e : j.at("schedules"))
            if (e.at("scene_class") == cls && e.at("target") == target && e.at("model") == model) return e;
    } catch (const nlohmann::json::exception &e) {
        throw Error("tuned schedules " + file + " are not in the tuner's format: " + e.what());
    }
    return nullptr;
}

// tuned.json's key for a target (cmake/GjpTunedSchedules.cmake): opencl, or
// the instruction set, where host means the widest this CPU runs.
std::string tuning_key(const std::string &target) {
    if (target.find("opencl") != std::string::npos) return "opencl";
    if (target.rfind("host", 0) == 0) return to_string(widest_cpu_isa());
    return to_string(instruction_set_of(target));
}

}  // namespace

std::string scene_class(const Scene &scene) {
    return beam_word(scene.beam) + "/" +
           (analyse_scene(scene).columns_share_in_plane_line ? "column_shared" : "generic");
}

std::string default_tuning_file() {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const fs::path installed = self.parent_path().parent_path() / "share" / "gjp" / "tuned.json";
        if (fs::exists(installed)) return installed.string();
    }
    return GJP_SOURCE_TUNING_FILE;
}

std::string scene_hash(const Scene &scene) {
    uint64_t h = 1469598103934665603ull;
    auto mix = [&](const void *data, size_t n) {
        const unsigned char *p = static_cast<const unsigned char *>(data);
        for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 1099511628211ull;
    };
    const int beam = scene.beam == BeamKind::cone ? 0 : 1;
    mix(&beam, sizeof beam);
    mix(scene.volume.shape.data(), sizeof scene.volume.shape);
    mix(scene.volume.spacing.data(), sizeof scene.volume.spacing);
    mix(scene.volume.offset.data(), sizeof scene.volume.offset);
    mix(&scene.detector, sizeof scene.detector);
    for (const GeometryRow &g : scene.views) mix(g.data(), sizeof g);
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", (unsigned long long)h);
    return text;
}

VariantRequest scene_variant_request(const SceneFile &sf, const std::string &target, const std::string &tuning_file,
                                     const std::string &function_name) {
    const Scene &scene = sf.scene;
    const SceneTraits traits = analyse_scene(scene);
    const bool opencl = target.find("opencl") != std::string::npos;
    VariantRequest r;
    r.function_name =
        function_name.empty() ? "gjp_" + c_name(scene.name) + (opencl ? "_opencl" : "_cpu") : function_name;
    r.params["kernel"] = to_string(sf.model).substr(4);  // gjp-lin -> lin
    r.params["beam"] = beam_word(scene.beam);
    // The column-shared form has a CPU schedule only.
    const bool column_shared = traits.columns_share_in_plane_line && !opencl;
    r.params["column_shared"] = column_shared ? "true" : "false";
    // The column-shared form's z interpolation, as the built-ins order it
    // (variants/CMakeLists.txt): the gather per row and plane (0) first on
    // every ISA, faster than any block since its rows read their z windows
    // and its volume lines are prefetched (S256, Zen 5 VM: AVX-512 2.60
    // against 6.81 ms for blocks of 8, AVX2 3.74 against 7.16), and it
    // admits any cone where z never drives. With 64-bit indexing the gather
    // reads with Halide's own loads (schedules/gather_instructions.h), and
    // the largest block the scene admits is faster (S1024 in one call, 36
    // views, same VM, AVX-512: 379 against 553 ms per projection).
    const bool large = needs_large_buffers(scene);
    const int plane_block = large ? largest_plane_block(traits) : 0;
    if (column_shared) r.params["plane_block"] = std::to_string(plane_block);
    std::string axes;
    for (int k = 0; k < 3; k++)
        if (traits.drives[size_t(k)]) axes += "xyz"[k];
    r.params["driving_axes"] = axes;
    if (opencl) r.params["tile_rows"] = "32", r.params["tile_cols"] = "4";
    else r.params["vector_width"] = "0";  // the target's natural width
    r.target = target + (large ? "-large_buffers" : "");

    const std::string cls = beam_word(scene.beam) + "/" + (column_shared ? "column_shared" : "generic");
    const nlohmann::json tuned = tuned_entry(tuning_file, cls, tuning_key(target), to_string(sf.model));
    if (!tuned.is_null()) {
        const nlohmann::json tuned_params = tuned.value("params", nlohmann::json::object());
        for (const auto &[key, value] : tuned_params.items())
            r.params[key] = value.is_string() ? value.get<std::string>() : value.dump();
        r.autoscheduler = tuned.value("autoscheduler", std::string());
    }

    nlohmann::json &d = r.describe;
    d["model"] = to_string(sf.model);
    d["beam"] = beam_word(scene.beam);
    d["form"] = column_shared ? "column_shared" : "generic";
    d["direction"] = "forward";
    d["scene_class"] = cls;
    d["scene"] = {{"name", scene.name},
                  {"hash", scene_hash(scene)},
                  {"volume_shape", scene.volume.shape},
                  {"voxel_size_mm", scene.volume.spacing},
                  {"detector", {scene.detector.rows, scene.detector.cols}},
                  {"n_angles", scene.n_angles()}};
    d["traits"] = {{"pipeline_axes", to_string(traits.axes)},
                   {"drives", {traits.drives[0], traits.drives[1], traits.drives[2]}},
                   {"columns_share_in_plane_line", traits.columns_share_in_plane_line},
                   {"largest_z_increment", traits.largest_z_increment}};
    d["limits"] = {{"large_buffers", large},
                   {"max_bytes_per_buffer", large ? nlohmann::json("2^63") : nlohmann::json(2147483647)}};
    d["tuned"] = tuned.is_null() ? nlohmann::json(false) : tuned;
    d["summary"] =
        d["beam"].get<std::string>() + ", " + d["form"].get<std::string>() +
        (column_shared ? " (plane block " + std::to_string(plane_block) + ")" : "") + ", driving axes " + axes +
        (traits.axes.is_identity() ? "" : " (pipeline axes x, y, z = world " + to_string(traits.axes) + ")") +
        (large ? ", large_buffers" : "") + (tuned.is_null() ? ", default schedule" : ", tuned schedule");
    return r;
}

VariantRequest scene_backprojector_request(const SceneFile &sf, const std::string &target,
                                           const std::string &function_name) {
    const Scene &scene = sf.scene;
    const bool opencl = target.find("opencl") != std::string::npos;
    VariantRequest r;
    r.generator = "gjp_backward";
    r.function_name = function_name.empty() ? "gjp_" + c_name(scene.name) + (opencl ? "_opencl" : "_cpu") + "_backward"
                                            : function_name;
    r.params["model"] = "gjp";
    r.params["kernel"] = to_string(sf.model).substr(4);  // gjp-lin -> lin
    r.params["beam"] = beam_word(scene.beam);
    // The column-shared transpose where the runtime runs it (CPU only; the
    // registry's condition: a library it would refuse is no use).
    const bool column_shared = column_shared_transpose_runs(analyse_scene(scene)) && !opencl;
    r.params["column_shared"] = column_shared ? "true" : "false";
    if (opencl) r.params["tile_rows"] = "32", r.params["tile_cols"] = "4";
    else r.params["vector_width"] = "0";  // the target's natural width
    const bool large = needs_large_buffers(scene);
    r.target = target + (large ? "-large_buffers" : "");
    nlohmann::json &d = r.describe;
    d["model"] = to_string(sf.model);
    d["beam"] = beam_word(scene.beam);
    d["form"] = column_shared ? "column_shared" : "generic";
    d["direction"] = "backward";
    d["scene"] = {{"name", scene.name},
                  {"hash", scene_hash(scene)},
                  {"volume_shape", scene.volume.shape},
                  {"voxel_size_mm", scene.volume.spacing},
                  {"detector", {scene.detector.rows, scene.detector.cols}},
                  {"n_angles", scene.n_angles()}};
    d["limits"] = {{"large_buffers", large},
                   {"max_bytes_per_buffer", large ? nlohmann::json("2^63") : nlohmann::json(2147483647)}};
    d["summary"] = "matched backprojector, " + d["beam"].get<std::string>() + ", " + d["form"].get<std::string>() +
                   (large ? ", large_buffers" : "");
    return r;
}

}  // namespace gjp
