#pragma once
// The ramp filter of filtered backprojection, applied along detector rows
// (the u direction) by FFT (FFTW), with an apodisation window.
#include <string>
#include <vector>

#include "arrays.h"

namespace gjp {

enum class FilterWindow { ram_lak, shepp_logan, cosine, hamming, hann };
// "ram-lak", "shepp-logan", "cosine", "hamming", "hann"; throws Error otherwise.
FilterWindow parse_filter_window(const std::string &name);
const char *to_string(FilterWindow window);

// The filter's frequency response on a zero-padded row of `padded` samples
// of spacing `spacing` (bins 0 .. padded / 2): the DFT of the band-limited
// ramp's sampled impulse response (Kak & Slaney, Eq. 3.61: h(0) = 1/(4 t^2),
// h(odd n) = -1/(pi n t)^2, h(even n) = 0), times `spacing` (the
// convolution's quadrature), times the window at the bin's fraction of the
// Nyquist frequency. Sampling h rather than |f| keeps the DC term right.
std::vector<double> ramp_response(int padded, double spacing, FilterWindow window);

// The row length after zero-padding: the smallest power of two >= 2 cols,
// so that the circular convolution never wraps a row onto itself.
int ramp_padded_length(int64_t cols);

// Filters every row of every projection in place; `spacing[k]` is the
// column spacing (mm) of projection k where the filter applies (FDK: the
// virtual detector through the rotation axis). OpenMP over rows.
void ramp_filter_rows(Projections &projections, const std::vector<double> &spacing, FilterWindow window);

}  // namespace gjp
