#include "bench_rtk.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli.h"
#include "gjp/image_io.h"
#include "gjp/scene_analysis.h"

namespace gjp::cli::bench {

namespace fs = std::filesystem;

bool run_rtk(const RtkOptions &o, const Scene &s, const Volume &volume, const std::string &dir, Row &row,
             Projections &out, std::string &why) {
    if (s.beam != BeamKind::cone) return why = "RTK's vector geometry is cone beam only", false;
    const std::string py = o.python.empty() ? tool_script_path("../.venv-rtk/bin/python", "GJP_RTK_PYTHON") : o.python;
    if (std::system((shell_quote(py) + " -c 'from itk import RTK' >/dev/null 2>&1").c_str()) != 0)
        return why = "no python with itk-rtk at " + py + " (scripts/install-rtk.sh, or --rtk-python)", false;
    const std::string vol = dir + "/rtk_volume.raw", geo = dir + "/rtk_views.txt", proj = dir + "/rtk_joseph.raw",
                      log = dir + "/rtk_joseph.log";
    write_volume(vol, volume);
    write_geometry_rows(geo, s);
    auto triple = [](const auto &a) {
        std::ostringstream t;
        t.precision(17);
        t << a[0] << "," << a[1] << "," << a[2];
        return t.str();
    };
    const std::string cmd = shell_quote(py) + " " + shell_quote(tool_script_path("rtk_joseph.py", nullptr)) +
                            " --volume " + shell_quote(vol) + " --shape " + triple(s.volume.shape) + " --spacing " +
                            triple(s.volume.spacing) + " --offset " + triple(s.volume.offset) + " --geometry " +
                            shell_quote(geo) + " --detector " + std::to_string(s.detector.rows) + "," +
                            std::to_string(s.detector.cols) + " --out " + shell_quote(proj) + " --threads " +
                            std::to_string(o.threads) + " --runs " + std::to_string(o.runs) + " > " + shell_quote(log) +
                            " 2>&1";
    if (std::system(cmd.c_str()) != 0) return why = "tools/rtk_joseph.py failed (see " + log + ")", false;
    std::ifstream in(log);
    std::string key, version;
    double median_ms = NAN, min_ms = NAN;
    while (in >> key) {
        if (key == "rtk") in >> version;
        else if (key == "ms_per_projection_median") in >> median_ms;
        else if (key == "ms_per_projection_min") in >> min_ms;
    }
    if (!std::isfinite(median_ms)) return why = "no time in " + log, false;
    out = read_projections(proj, {s.n_angles(), s.detector.rows, s.detector.cols});
    fs::remove(vol);
    row.name = "rtk_joseph";
    row.implementation = "RTK (ITK " + version + ")";
    row.model = "gjp-lin";  // Joseph's method: the same interpolation (agrees to ~1e-6)
    row.backend = "cpu, " + std::to_string(o.threads) + " threads";
    row.form = "JosephForwardProjectionImageFilter";
    const double n = double(s.n_angles());
    fill_speed(row, {min_ms * n * 1e-3, median_ms * n * 1e-3}, s.n_angles(), count_ray_samples(s));
    row.ms_min = min_ms;
    row.min_s = min_ms * n * 1e-3;
    return true;
}

}  // namespace gjp::cli::bench
