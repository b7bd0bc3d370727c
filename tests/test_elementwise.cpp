// The element-wise passes of the iterative methods (runtime/src/elementwise.h)
// against plain loops in double, on lengths that leave vector tails and span
// the reductions' chunks, with the non-finite values they must step over.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "elementwise.h"

namespace {

using namespace gjp::detail;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::vector<float> random_values(size_t n, float lo, float hi, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(lo, hi);
    std::vector<float> v(n);
    for (float &x : v) x = u(rng);
    return v;
}

TEST(Elementwise, LargestFiniteStepsOverNaNAndInf) {
    for (int64_t n : {1, 7, 33, 65536, 65536 * 3 + 5}) {
        std::vector<float> s = random_values(size_t(n), 0.0f, 10.0f, unsigned(n));
        s[size_t(n / 2)] = 123.5f;  // the largest finite value, in the middle
        if (n > 3) {
            s[0] = kNaN;
            s[1] = kInf;
            s[size_t(n - 1)] = -kInf;
        }
        double want = 0.0;
        for (float v : s)
            if (std::isfinite(v)) want = std::max(want, double(v));
        EXPECT_EQ(largest_finite(s.data(), n), float(want)) << "n = " << n;
    }
    const std::vector<float> none{kNaN, kInf, -1.0f};
    EXPECT_EQ(largest_finite(none.data(), 3), 0.0f);
}

TEST(Elementwise, InvertAboveTheFloorOnly) {
    const float floor = 0.5f;
    const std::vector<float> s{0.0f, 0.5f, 0.5000001f, 2.0f, -3.0f, kNaN, kInf, 1e-30f, 4.0f};
    std::vector<float> c(s.size());
    invert_above(s.data(), int64_t(s.size()), floor, c.data());
    for (size_t i = 0; i < s.size(); i++) {
        const bool inverted = std::isfinite(s[i]) && s[i] > floor;
        EXPECT_EQ(c[i], inverted ? 1.0f / s[i] : 0.0f) << "s = " << s[i];
    }
}

TEST(Elementwise, RelaxedUpdateWithAndWithoutTheClamp) {
    const int64_t n = 1000 + 3;
    const std::vector<float> x0 = random_values(size_t(n), -1.0f, 1.0f, 1), c = random_values(size_t(n), 0.0f, 2.0f, 2),
                             d = random_values(size_t(n), -1.0f, 1.0f, 3);
    for (bool nonnegative : {false, true}) {
        std::vector<float> x = x0;
        relaxed_update(x.data(), c.data(), d.data(), n, 0.7f, nonnegative);
        for (size_t i = 0; i < size_t(n); i++) {
            double want = double(x0[i]) + 0.7 * double(c[i]) * double(d[i]);
            if (nonnegative) want = std::max(want, 0.0);
            EXPECT_NEAR(x[i], want, 1e-6) << i;
            if (nonnegative) {
                EXPECT_GE(x[i], 0.0f);
            }
        }
    }
}

TEST(Elementwise, WeighedResidualAndItsSquaredNorm) {
    const int64_t n = 65536 * 2 + 17;
    const std::vector<float> b = random_values(size_t(n), 0.0f, 5.0f, 4), p0 = random_values(size_t(n), 0.0f, 5.0f, 5),
                             w = random_values(size_t(n), 0.0f, 1.0f, 6);
    std::vector<float> p = p0;
    const double sum = weigh_residual_parallel(b.data(), p.data(), w.data(), n);
    double want = 0.0;
    for (size_t i = 0; i < size_t(n); i++) {
        const double d = double(b[i] - p0[i]);
        want += d * d;
        EXPECT_EQ(p[i], (b[i] - p0[i]) * w[i]) << i;
    }
    EXPECT_NEAR(sum, want, 1e-12 * want);
}

TEST(Elementwise, WidenBfloat16IsTheUpperHalf) {
    const std::vector<uint16_t> h{0x3f80, 0xc000, 0x7f80, 0x0000, 0x3eab, 0x4049};
    std::vector<float> c(h.size());
    widen_bfloat16(h.data(), int64_t(h.size()), c.data());
    const float want[] = {1.0f, -2.0f, kInf, 0.0f};
    for (size_t i = 0; i < 4; i++) EXPECT_EQ(c[i], want[i]);
    for (size_t i = 0; i < h.size(); i++) {
        uint32_t bits;
        std::memcpy(&bits, &c[i], sizeof bits);
        EXPECT_EQ(bits, uint32_t(h[i]) << 16);
    }
}

}  // namespace
