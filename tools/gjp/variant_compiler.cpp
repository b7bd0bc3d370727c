#include "variant_compiler.h"

#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "gjp/error.h"
#include "gjp/library_loader.h"

namespace fs = std::filesystem;

namespace gjp {

namespace {

// Single quotes for /bin/sh, so paths and parameters pass through unchanged.
std::string shell_quoted(const std::string &s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

// Runs a shell command; returns its exit status and its output (stdout and stderr).
int run_command(const std::string &command, std::string *output) {
    FILE *pipe = popen((command + " 2>&1").c_str(), "r");
    if (!pipe) throw Error("cannot run '" + command + "'");
    std::array<char, 4096> buffer{};
    size_t n = 0;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output->append(buffer.data(), n);
    const int status = pclose(pipe);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

bool valid_symbol(const std::string &name) {
    if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) return false;
    for (char c : name)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
    return true;
}

std::string plugin_for(const std::string &autoscheduler) {
    const std::map<std::string, std::string> plugins = {{"Mullapudi2016", "libautoschedule_mullapudi2016.so"},
                                                        {"Adams2019", "libautoschedule_adams2019.so"},
                                                        {"Li2018", "libautoschedule_li2018.so"}};
    const auto it = plugins.find(autoscheduler);
    if (it == plugins.end())
        throw Error("unknown autoscheduler '" + autoscheduler + "' (expected Mullapudi2016, Adams2019 or Li2018)");
    const std::string path = std::string(GJP_HALIDE_PLUGIN_DIR) + "/" + it->second;
    if (!fs::exists(path)) throw Error("autoscheduler plugin " + path + " is not installed");
    return path;
}

}  // namespace

std::string generator_executable() {
    if (const char *env = std::getenv("GJP_GENERATOR"); env && *env) {
        if (!fs::exists(env)) throw Error(std::string("GJP_GENERATOR names ") + env + ", which does not exist");
        return env;
    }
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const fs::path installed = self.parent_path() / "gjp_generators";
        if (fs::exists(installed)) return installed.string();
    }
    if (fs::exists(GJP_GENERATOR_BUILD_PATH)) return GJP_GENERATOR_BUILD_PATH;
    throw Error("no generator executable: set GJP_GENERATOR to the gjp_generators program");
}

CompiledVariant compile_variant(const VariantRequest &request, const std::string &out_dir) {
    if (!valid_symbol(request.function_name))
        throw Error("function name '" + request.function_name + "' is not a C identifier");
    fs::create_directories(out_dir);
    const fs::path dir = fs::absolute(out_dir);
    const std::string fn = request.function_name;
    CompiledVariant out;
    out.dir = dir.string();
    out.static_library = (dir / (fn + ".a")).string();
    out.header = (dir / (fn + ".h")).string();
    out.shared_library = (dir / ("lib" + fn + ".so")).string();
    out.manifest = (dir / "manifest.json").string();
    fs::remove(out.manifest);  // a failed compile leaves no manifest behind

    // ---- the generator: static library (with its Halide runtime) and header
    std::string command = shell_quoted(generator_executable()) + " -g " + shell_quoted(request.generator) + " -f " +
                          shell_quoted(fn) + " -o " + shell_quoted(out.dir) +
                          // An autoscheduler's choice is kept beside the library (<fn>.schedule.h).
                          " -e static_library,c_header,stmt" + (request.autoscheduler.empty() ? "" : ",schedule");
    std::map<std::string, std::string> params = request.params;
    if (!request.autoscheduler.empty()) {
        command +=
            " -p " + shell_quoted(plugin_for(request.autoscheduler)) + " -s " + shell_quoted(request.autoscheduler);
        params["auto_schedule"] = "true";
    }
    command += " target=" + shell_quoted(request.target);
    for (const auto &[key, value] : params) command += " " + shell_quoted(key + "=" + value);
    std::string log;
    if (run_command(command, &log) != 0) throw Error("the generator failed for " + fn + ":\n" + command + "\n" + log);

    // ---- the shared library: everything but the pipeline's three entry
    // points stays local, so several loaded libraries (each with its own
    // Halide runtime) do not bind to each other's runtime.
    const fs::path map_file = dir / (fn + ".map");
    {
        std::ofstream map(map_file);
        // (and the error-handler hook, so that the loader can turn Halide's
        // abort() on a pipeline error into an Error)
        map << "{ global: " << fn << "; " << fn << "_argv; " << fn
            << "_metadata; halide_set_error_handler; local: *; };\n";
        if (!map) throw Error("cannot write " + map_file.string());
    }
    const char *cxx = std::getenv("CXX");
    const std::string link = shell_quoted(cxx && *cxx ? cxx : "c++") + " -shared -o " +
                             shell_quoted(out.shared_library) + " -Wl,--whole-archive " +
                             shell_quoted(out.static_library) + " -Wl,--no-whole-archive" +
                             " -Wl,--version-script=" + shell_quoted(map_file.string()) + " -lpthread -ldl -lm";
    log.clear();
    if (run_command(link, &log) != 0) throw Error("linking " + out.shared_library + " failed:\n" + link + "\n" + log);

    // ---- the manifest: what was compiled, for the loader and for people
    nlohmann::json manifest;
    manifest["gjp_manifest"] = kManifestVersion;
    manifest["function_name"] = fn;
    manifest["generator"] = request.generator;
    manifest["target"] = request.target;
    manifest["params"] = params;
    manifest["autoscheduler"] = request.autoscheduler;
    manifest["static_library"] = fs::path(out.static_library).filename().string();
    manifest["shared_library"] = fs::path(out.shared_library).filename().string();
    manifest["header"] = fs::path(out.header).filename().string();
    manifest["describe"] = request.describe.is_null() ? nlohmann::json::object() : request.describe;
    const fs::path temp = dir / "manifest.json.tmp";
    {
        std::ofstream f(temp);
        f << manifest.dump(2) << "\n";
        if (!f) throw Error("cannot write " + temp.string());
    }
    fs::rename(temp, out.manifest);
    return out;
}

}  // namespace gjp
