#include "cli.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>

#include <unistd.h>

#include "gjp/opencl_devices.h"

namespace gjp::cli {

namespace {
bool gpu_device_node_present() {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists("/dev/kfd", ec)) return true;
    for (const char *dir : {"/dev/dri", "/dev"}) {
        for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
            const std::string name = it->path().filename().string();
            if (name.rfind("renderD", 0) == 0 || name.rfind("card", 0) == 0 || name.rfind("nvidia", 0) == 0)
                return true;
        }
    }
    return false;
}
}  // namespace

std::vector<int64_t> evenly_spaced_views(int64_t n, int views) {
    const int64_t want = views <= 0 || views >= n ? n : int64_t(views);
    std::vector<int64_t> out;
    for (int64_t k = 0; k < want; k++) out.push_back(k * n / want);
    return out;
}

Scene view_subset(const Scene &scene, int views) {
    if (views < 0) throw Error("--views must be 0 (all) or more, got " + std::to_string(views));
    if (views <= 0 || views >= int(scene.n_angles())) return scene;
    Scene s = scene;
    s.views.clear();
    for (int64_t k : evenly_spaced_views(scene.n_angles(), views)) s.views.push_back(scene.views[size_t(k)]);
    s.name = scene.name + " (" + std::to_string(views) + " of " + std::to_string(scene.n_angles()) + " views)";
    return s;
}

std::vector<std::string> comma_list(const std::string &text) {
    std::vector<std::string> out;
    std::stringstream in(text);
    std::string part;
    while (std::getline(in, part, ','))
        if (!part.empty()) out.push_back(part);
    return out;
}

bool contains_one_of(const std::string &name, const std::string &parts) {
    for (const std::string &part : comma_list(parts))
        if (name.find(part) != std::string::npos) return true;
    return false;
}

std::string fmt(const char *format, double value) {
    if (!std::isfinite(value)) return "-";
    char b[64];
    std::snprintf(b, sizeof b, format, value);
    return b;
}

std::vector<double> time_runs(const std::function<void()> &run, int runs, WarmUp warm_up,
                              const std::function<void(int, double)> &after_each) {
    if (warm_up == WarmUp::first) run();
    std::vector<double> t;
    for (int k = 0; k < std::max(runs, 1); k++) {
        const auto t0 = std::chrono::steady_clock::now();
        run();
        t.push_back(seconds_since(t0));
        if (after_each) after_each(k + 1, t.back());
    }
    std::sort(t.begin(), t.end());
    return t;
}

int exit_status = 0;
bool verbose = false;

void PhaseClock::mark(const char *phase) {
    const auto now = std::chrono::steady_clock::now();
    if (verbose)
        std::fprintf(stderr, "gjp: %-28s %8.2f ms\n", phase, 1e3 * std::chrono::duration<double>(now - last_).count());
    last_ = now;
}

double seconds_before_main() {
    // The process's start time (field 22 of /proc/self/stat, in clock ticks
    // since boot) against CLOCK_BOOTTIME now.
    std::FILE *f = std::fopen("/proc/self/stat", "r");
    if (!f) return -1;
    char buffer[4096];
    const size_t n = std::fread(buffer, 1, sizeof buffer - 1, f);
    std::fclose(f);
    buffer[n] = 0;
    const char *p = std::strrchr(buffer, ')');  // the command name may hold spaces
    if (!p) return -1;
    unsigned long long start_ticks = 0;
    int field = 2;
    for (const char *q = p + 1; *q && field < 22; q++)
        if (*q == ' ' && ++field == 22) start_ticks = std::strtoull(q + 1, nullptr, 10);
    timespec now{};
    clock_gettime(CLOCK_BOOTTIME, &now);
    return double(now.tv_sec) + 1e-9 * double(now.tv_nsec) - double(start_ticks) / double(sysconf(_SC_CLK_TCK));
}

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

bool run_plot_script(const std::string &script, const std::vector<std::string> &args, const char *env_override) {
    const std::string path = tool_script_path(script, env_override);
    if (access(path.c_str(), R_OK) != 0) {
        std::fprintf(stderr, "gjp: warning: plot skipped: plot script '%s' not found%s\n", path.c_str(),
                     env_override ? (std::string(" (set ") + env_override + ")").c_str() : "");
        return false;
    }
    const std::string python = find_python_with_matplotlib();
    if (python.empty()) {
        std::fprintf(stderr,
                     "gjp: warning: plot skipped: no python3 with matplotlib found (tried /usr/bin/python3 and "
                     "python3 on PATH; install python3-matplotlib)\n");
        return false;
    }
    std::string cmd = python + " " + shell_quote(path);
    for (const std::string &a : args) cmd += " " + shell_quote(a);
    const int rc = std::system(cmd.c_str());
    if (rc != 0) throw Error("plot script failed (" + cmd + ", status " + std::to_string(rc) + ")");
    return true;
}

std::string shape_text(const std::array<int64_t, 3> &s) {
    return std::to_string(s[0]) + "x" + std::to_string(s[1]) + "x" + std::to_string(s[2]);
}

Backend choose_backend(const std::string &asked) {
    if (asked == "cpu") return Backend::cpu;
    if (asked == "opencl") {
        require_opencl();
        return Backend::opencl;
    }
    if (asked != "auto") throw Error("--backend must be cpu, opencl or auto, got '" + asked + "'");
    // Every GPU driver opens a device node (/dev/dri, /dev/nvidia*, /dev/kfd):
    // where there is none, no OpenCL platform can offer a GPU, and starting
    // one (PoCL: 60-120 ms) would only cost a small call its start-up.
    // A GPU counts where Halide's OpenCL runtime would take it (its platform
    // and device rules, HL_OCL_PLATFORM_NAME, HL_OCL_DEVICE_TYPE).
    if (gpu_device_node_present()) {
        if (opencl_runs_on_a_gpu()) return Backend::opencl;
        for (const OpenClDevice &d : opencl_devices())
            if (d.type == "GPU") {
                const std::optional<OpenClDevice> &taken = opencl_pipeline_device();
                std::fprintf(stderr,
                             "gjp: backend auto: the OpenCL GPU %s (%s) is there, but Halide's OpenCL runtime "
                             "would take %s; HL_OCL_PLATFORM_NAME or HL_OCL_DEVICE_TYPE=gpu choose it; using the CPU\n",
                             d.device.c_str(), d.platform.c_str(),
                             taken ? (taken->device + " (" + taken->platform + ")").c_str() : "no device");
                return Backend::cpu;
            }
    }
    std::fprintf(stderr, "gjp: backend auto: no OpenCL GPU found, using the CPU\n");
    return Backend::cpu;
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

// The scene's rows as a geometry file (ASTRA's vector rows, conventions).
void write_geometry_rows(const std::string &path, const Scene &s) {
    std::ostringstream g;
    g << "# " << to_string(s.beam) << " rows (mm) of " << s.name << ": " << s.n_angles() << " views, detector "
      << s.detector.rows << "x" << s.detector.cols << ", volume " << shape_text(s.volume.shape) << "\n";
    char num[40];
    for (const GeometryRow &v : s.views) {
        for (size_t k = 0; k < v.size(); k++) {
            std::snprintf(num, sizeof num, "%.17g", v[k]);
            g << (k ? " " : "") << num;
        }
        g << "\n";
    }
    write_text_file(path, g.str());
}

}  // namespace gjp::cli
