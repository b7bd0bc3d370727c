#include "gjp/ramp_filter.h"

#include <fftw3.h>

#include <cmath>
#include <complex>
#include <memory>
#include <mutex>

#include <omp.h>

#include "gjp/error.h"

namespace gjp {

namespace {

// FFTW's planner is not thread-safe; executing a plan on new arrays is.
std::mutex planner_mutex;

struct FftwPlans {
    fftwf_plan forward = nullptr, inverse = nullptr;
    float *real = nullptr;
    fftwf_complex *spectrum = nullptr;
    // plan = false: only the (aligned) buffers, for executing a shared plan.
    FftwPlans(int n, bool plan) {
        std::lock_guard<std::mutex> lock(planner_mutex);
        real = fftwf_alloc_real(size_t(n));
        spectrum = fftwf_alloc_complex(size_t(n / 2 + 1));
        if (!real || !spectrum) {
            fftwf_free(real);
            fftwf_free(spectrum);
            throw Error("out of memory for the ramp filter's FFT buffers");
        }
        if (!plan) return;
        forward = fftwf_plan_dft_r2c_1d(n, real, spectrum, FFTW_ESTIMATE);
        inverse = fftwf_plan_dft_c2r_1d(n, spectrum, real, FFTW_ESTIMATE);
        if (!forward || !inverse) throw Error("FFTW could not plan a transform of " + std::to_string(n));
    }
    ~FftwPlans() {
        std::lock_guard<std::mutex> lock(planner_mutex);
        if (forward) fftwf_destroy_plan(forward);
        if (inverse) fftwf_destroy_plan(inverse);
        fftwf_free(real);
        fftwf_free(spectrum);
    }
    FftwPlans(const FftwPlans &) = delete;
    FftwPlans &operator=(const FftwPlans &) = delete;
};

double window_at(FilterWindow window, double x) {  // x: fraction of Nyquist, 0 .. 1
    switch (window) {
        case FilterWindow::ram_lak:
            return 1.0;
        case FilterWindow::shepp_logan:
            return x == 0.0 ? 1.0 : std::sin(M_PI_2 * x) / (M_PI_2 * x);
        case FilterWindow::cosine:
            return std::cos(M_PI_2 * x);
        case FilterWindow::hamming:
            return 0.54 + 0.46 * std::cos(M_PI * x);
        case FilterWindow::hann:
            return 0.5 + 0.5 * std::cos(M_PI * x);
    }
    return 1.0;
}

void check_spacing(double spacing) {
    if (!(spacing > 0.0) || !std::isfinite(spacing)) throw Error("ramp filter: detector spacing must be positive");
}

}  // namespace

FilterWindow parse_filter_window(const std::string &name) {
    if (name == "ram-lak") return FilterWindow::ram_lak;
    if (name == "shepp-logan") return FilterWindow::shepp_logan;
    if (name == "cosine") return FilterWindow::cosine;
    if (name == "hamming") return FilterWindow::hamming;
    if (name == "hann") return FilterWindow::hann;
    throw Error("unknown filter window '" + name + "': use ram-lak, shepp-logan, cosine, hamming or hann");
}

const char *to_string(FilterWindow window) {
    switch (window) {
        case FilterWindow::ram_lak:
            return "ram-lak";
        case FilterWindow::shepp_logan:
            return "shepp-logan";
        case FilterWindow::cosine:
            return "cosine";
        case FilterWindow::hamming:
            return "hamming";
        case FilterWindow::hann:
            return "hann";
    }
    return "?";
}

int ramp_padded_length(int64_t cols) {
    if (cols < 1 || cols > (int64_t(1) << 28)) throw Error("detector row of " + std::to_string(cols) + " columns");
    int n = 1;
    while (n < 2 * cols) n *= 2;
    return n;
}

std::vector<double> ramp_response(int padded, double spacing, FilterWindow window) {
    check_spacing(spacing);
    // h(n) for n = -(padded/2 - 1) .. padded/2, circularly; its DFT is real
    // (h is even): H(k) = h(0) + 2 sum_{n odd} h(n) cos(2 pi k n / padded).
    const int half = padded / 2;
    std::vector<double> response(size_t(half + 1), 0.0);
    for (int k = 0; k <= half; k++) {
        double sum = 1.0 / (4.0 * spacing * spacing);
        for (int n = 1; n < half; n += 2)
            sum += 2.0 * (-1.0 / (M_PI * M_PI * double(n) * double(n) * spacing * spacing)) *
                   std::cos(2.0 * M_PI * double(k) * double(n) / double(padded));
        // n = half (odd only when half = 1) is its own mirror image.
        if (half % 2 == 1)
            sum += -1.0 / (M_PI * M_PI * double(half) * double(half) * spacing * spacing) * std::cos(M_PI * double(k));
        response[size_t(k)] = spacing * sum * window_at(window, double(k) / double(half));
    }
    return response;
}

void ramp_filter_rows(Projections &projections, const std::vector<double> &spacing, FilterWindow window) {
    if (int64_t(spacing.size()) != projections.n_angles)
        throw Error("ramp filter: one spacing per projection expected");
    if (projections.n_angles == 0 || projections.rows == 0) return;
    const int padded = ramp_padded_length(projections.cols);
    const int64_t cols = projections.cols, rows = projections.rows;
    // The response scales as 1 / spacing (ramp_response: spacing times a sum
    // of terms in 1 / spacing^2): made once for spacing 1, scaled per view.
    // (Views whose spacings differ in the last bits, as vector geometries'
    // do, had cost a response each: 360 x 8 K cosines for S128.)
    for (const double s : spacing) check_spacing(s);
    const std::vector<double> unit = ramp_response(padded, 1.0, window);
    FftwPlans shared(padded, true);
    // One pair of buffers per thread, allocated before the parallel loop so
    // that running out of memory is an Error, not a skipped row.
    std::vector<std::unique_ptr<FftwPlans>> buffers;
    const int threads = omp_get_max_threads();
    for (int t = 0; t < threads; t++) buffers.emplace_back(new FftwPlans(padded, false));
#pragma omp parallel for schedule(static)
    for (int64_t line = 0; line < projections.n_angles * rows; line++) {
        float *real = buffers[size_t(omp_get_thread_num())]->real;
        fftwf_complex *spectrum = buffers[size_t(omp_get_thread_num())]->spectrum;
        float *row = projections.data.data() + size_t(line * cols);
        // FFTW's inverse is unnormalised: divide by the length too.
        const double scale = 1.0 / (spacing[size_t(line / rows)] * double(padded));
        for (int64_t c = 0; c < cols; c++) real[c] = row[c];
        for (int64_t c = cols; c < padded; c++) real[c] = 0.0f;
        fftwf_execute_dft_r2c(shared.forward, real, spectrum);
        for (int k = 0; k <= padded / 2; k++) {
            const float g = float(unit[size_t(k)] * scale);
            spectrum[k][0] *= g;
            spectrum[k][1] *= g;
        }
        fftwf_execute_dft_c2r(shared.inverse, spectrum, real);
        for (int64_t c = 0; c < cols; c++) row[c] = real[c];
    }
}

}  // namespace gjp
