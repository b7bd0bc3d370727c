#pragma once
// RTK's Joseph forward projector as one row of gjp bench, run through
// tools/rtk_joseph.py in the python that has itk-rtk (scripts/install-rtk.sh).
#include <string>

#include "bench_rows.h"

namespace gjp::cli::bench {

struct RtkOptions {
    std::string python;  // "": .venv-rtk/bin/python of the source tree, or $GJP_RTK_PYTHON
    int threads = 2;
    int runs = 5;  // timed runs after one warm-up
};

// Projects `volume` with RTK on the scene's rows (cone beam only), fills
// `row` with its times and `out` with its projections; false, with the
// reason in `why`, when RTK cannot run. dir holds the exchanged files.
bool run_rtk(const RtkOptions &o, const Scene &s, const Volume &volume, const std::string &dir, Row &row,
             Projections &out, std::string &why);

}  // namespace gjp::cli::bench
