#pragma once
// The 1D interpolation kernels w(d), d in [0, 1), of the paper's Eqs. 13-14.
// Both satisfy w(1 - d) = 1 - w(d) (Eq. 8) and w(0) = 1 (Eq. 9).
#include "Halide.h"

namespace gjp {

enum class Kernel { lin, spl };

// w_lin(d) = 1 - d (Eq. 13): bilinear interpolation within the sampling plane.
inline Halide::Expr w_lin(const Halide::Expr &d) {
    return 1.0f - d;
}

// w_spl(d) = 1 - 3 d^2 + 2 d^3 (Eq. 14): the Hann-like smooth kernel,
// written in Horner form.
inline Halide::Expr w_spl(const Halide::Expr &d) {
    return 1.0f + d * d * (2.0f * d - 3.0f);
}

inline Halide::Expr kernel_weight(Kernel kernel, const Halide::Expr &d) {
    return kernel == Kernel::lin ? w_lin(d) : w_spl(d);
}

}  // namespace gjp
