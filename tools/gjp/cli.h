#pragma once
// Shared pieces of the gjp command line: list parsing, the scene flags, and
// one register function per subcommand (each lives in its own cmd_*.cpp).
#include <CLI/CLI.hpp>

#include <array>
#include <chrono>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "gjp/error.h"
#include "gjp/output_files.h"  // write_text_file: reports written whole or not at all
#include "gjp/registry.h"
#include "gjp/scene.h"

namespace gjp::cli {

// "a,b,c" (or one value for all) -> N numbers; throws Error naming the flag.
template <size_t N, typename T>
std::array<T, N> parse_list(const std::string &text, const std::string &flag) {
    std::array<T, N> out{};
    std::vector<T> values;
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
        std::istringstream one(item);
        T v{};
        if (!(one >> v) || !(one >> std::ws).eof()) throw Error(flag + ": '" + item + "' is not a number");
        values.push_back(v);
    }
    if (values.size() == 1 && N > 1) values.assign(N, values[0]);
    if (values.size() != N)
        throw Error(flag + " expects " + std::to_string(N) + " comma-separated values, got '" + text + "'");
    std::copy(values.begin(), values.end(), out.begin());
    return out;
}

std::string shape_text(const std::array<int64_t, 3> &s);

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// "a,b,,c" -> {"a", "b", "c"}: the comma-separated lists of --only, --backend.
std::vector<std::string> comma_list(const std::string &text);
// Whether `name` contains one of the parts of the comma-separated `parts`.
bool contains_one_of(const std::string &name, const std::string &parts);
// printf of one number; "-" where it is NaN or infinite (a row not measured).
std::string fmt(const char *format, double value);

// `runs` timed calls of run (after one untimed warm-up call where asked),
// their times in seconds, sorted: the median is t[t.size() / 2]. after_each
// (if given) hears each run's number (from 1) and time: progress.
enum class WarmUp { first, done_by_caller };
std::vector<double> time_runs(const std::function<void()> &run, int runs, WarmUp warm_up,
                              const std::function<void(int, double)> &after_each = {});

// How a scene is given: --scene S<N>|P<N>, or a geometry file with its flags.
struct SceneOptions {
    std::string scene_name, geometry_file, geometry_type, detector_shape;
    std::string volume_shape, voxel_size, volume_offset;
    void add_to(CLI::App *cmd);
    Scene build() const;  // validated
};

// An evenly spaced subset of `views` of the scene's views (all for 0 or more
// than it has), so that a timing takes seconds, not minutes: every view is
// still a full projection. Its name says how many of how many. A negative
// count is an Error naming --views.
Scene view_subset(const Scene &scene, int views);
// Their indices: k n / views for k < views (all n for 0 or more than n).
std::vector<int64_t> evenly_spaced_views(int64_t n, int views);

// An option that takes one of a kind's names (common/gjp/variant_kinds.h)
// into `value`; another name is an Error that lists the names it knows.
template <typename Kind>
CLI::Option *add_kind_option(CLI::App *cmd, const std::string &flag, Kind &value, const std::string &help) {
    return cmd
        ->add_option_function<std::string>(
            flag, [&value](const std::string &name) { value = parse_kind<Kind>(name); }, help)
        ->default_str(to_string(value));
}

// --backend: cpu, opencl (Error when absent), or auto: OpenCL where a GPU is
// there to run it, else the CPU-SIMD pipeline (on a CPU, the CPU-SIMD schedule
// is faster than OpenCL through PoCL).
Backend choose_backend(const std::string &asked);
// Python helpers of this source tree (tools/*.py), run through the shell.
std::string shell_quote(const std::string &s);
// tools/NAME of this source tree, or $ENV_OVERRIDE when set.
std::string tool_script_path(const std::string &name, const char *env_override);
// A python3 that can import matplotlib: the system one first (a pyenv python3
// on PATH often lacks it), then whatever python3 PATH gives; "" if none.
std::string find_python_with_matplotlib();
// That python3 runs tools/SCRIPT (or $ENV_OVERRIDE) with args: false, after
// a warning that names what is missing, when it cannot run; Error when the
// script fails.
bool run_plot_script(const std::string &script, const std::vector<std::string> &args,
                     const char *env_override = nullptr);

// The scene's rows as a geometry file (12 numbers per view in mm, ASTRA's
// vector rows; docs/conventions.md), headed by a comment naming the scene.
void write_geometry_rows(const std::string &path, const Scene &scene);

// The exit status of the run: 0, or 2 when a check (agreement) failed.
extern int exit_status;

// gjp --verbose: each command reports the time of its phases on stderr.
extern bool verbose;
// Prints "gjp: <phase> <ms> ms" for the time since the last mark (or since
// construction) when --verbose is on; free otherwise.
class PhaseClock {
public:
    void mark(const char *phase);

private:
    std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};
// The time from the start of the process to main(): loading and relocating
// the shared libraries (the start-up cost --verbose reports first).
double seconds_before_main();

void register_info(CLI::App &app);
void register_phantom(CLI::App &app);
void register_project(CLI::App &app);
void register_compare(CLI::App &app);
void register_backproject(CLI::App &app);
void register_validate(CLI::App &app);  // gjp validate
void register_demo(CLI::App &app);      // gjp demo
void register_analytic(CLI::App &app);  // gjp analytic, gjp error
void register_bench(CLI::App &app);
void register_reconstruct(CLI::App &app);
void register_compile(CLI::App &app);     // gjp compile
void register_specialise(CLI::App &app);  // gjp specialise
void register_tune(CLI::App &app);        // gjp tune
void register_check(CLI::App &app);       // gjp check (GPU variants against the CPU)

}  // namespace gjp::cli
