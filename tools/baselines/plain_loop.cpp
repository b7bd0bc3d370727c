#include "plain_loop.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "detector_views.h"
#include "gjp/error.h"

namespace gjp {

namespace {

enum class Kernel { lin, spl };

Kernel parse_model(const std::string &model) {
    if (model == "gjp-lin") return Kernel::lin;
    if (model == "gjp-spl") return Kernel::spl;
    throw Error("plain loop: unknown model '" + model + "' (expected gjp-lin or gjp-spl)");
}

// Weight of the lower neighbour at distance d from it (Eqs. 13, 14).
template <Kernel K>
inline float weight(float d) {
    if constexpr (K == Kernel::lin) return 1.0f - d;
    else return 1.0f - d * d * (3.0f - 2.0f * d);
}

// One ray's sampling loop, prepared on the host.
struct RaySetup {
    int first = 0, last = -1;        // sampling planes inside (last < first: none)
    int stride_m = 0;                // volume stride along the driving axis
    int stride_a = 0, stride_b = 0;  // along the two other axes
    float o_a = 0, o_b = 0;          // the ray at plane 0, other axes (grid units)
    float top_a = 0, top_b = 0;      // N_k along the other axes (the upper zero layer)
    float rt_a = 0, rt_b = 0;        // sampling increment, other axes
    float step_mm = 0;               // |rt| in mm
};

}  // namespace

struct PlainLoopProjector::State {
    Scene scene;
    Kernel kernel;
    std::array<int64_t, 3> n;   // Nx, Ny, Nz
    std::array<int, 3> stride;  // padded z-fastest layout
    std::vector<float> padded;  // (x+1, y+1, z+1), zero border: 1 below, 2 above
    Projections out;

    // The ray through pixel (row, col) of view g, in grid units.
    RaySetup setup(const std::array<double, 3> &a, const std::array<double, 3> &r, bool cone) const {
        RaySetup s;
        int m = 0;
        for (int k = 1; k < 3; k++)
            if (std::abs(r[k]) > std::abs(r[m])) m = k;
        if (r[m] == 0.0) return s;
        const int ka = m == 0 ? 1 : 0, kb = m == 2 ? 1 : 2;
        std::array<double, 3> rt{}, o{};
        for (int k = 0; k < 3; k++) {
            rt[k] = k == m ? 1.0 : r[k] / r[m];
            o[k] = k == m ? 0.0 : a[k] - a[m] * rt[k];
        }
        // Exact range: other coordinates in [-1, N_k] (the zero exterior),
        // driving planes 0 .. N_m - 1, the source-to-pixel segment in cone beam.
        double lo = 0.0, hi = double(n[m] - 1);
        for (int k : {ka, kb}) {
            if (rt[k] == 0.0) {
                if (o[k] < -1.0 || o[k] > double(n[k])) return s;
                continue;
            }
            const double t0 = (-1.0 - o[k]) / rt[k], t1 = (double(n[k]) - o[k]) / rt[k];
            lo = std::max(lo, std::min(t0, t1));
            hi = std::min(hi, std::max(t0, t1));
        }
        if (cone) {
            lo = std::max(lo, std::min(a[m], a[m] + r[m]));
            hi = std::min(hi, std::max(a[m], a[m] + r[m]));
        }
        if (!(hi >= lo)) return s;
        s.first = int(std::ceil(lo));
        s.last = int(std::floor(hi));
        s.stride_m = stride[m];
        s.stride_a = stride[ka];
        s.stride_b = stride[kb];
        s.o_a = float(o[ka]);
        s.o_b = float(o[kb]);
        s.rt_a = float(rt[ka]);
        s.rt_b = float(rt[kb]);
        s.top_a = float(n[ka]);
        s.top_b = float(n[kb]);
        const VolumeGrid &g = scene.volume;
        double len2 = 0.0;
        for (int k = 0; k < 3; k++) len2 += (rt[k] * g.spacing[k]) * (rt[k] * g.spacing[k]);
        s.step_mm = float(std::sqrt(len2));
        return s;
    }

    // Algorithm 1's inner loop: bilinear in the sampling plane (Eq. 15 with
    // the driving coordinate an integer), four reads from the padded volume.
    template <Kernel K>
    float integrate(const RaySetup &s) const {
        // Offset of voxel (0, 0, 0) in the padded buffer.
        const float *base = padded.data() + stride[0] + stride[1] + stride[2];
        float acc = 0.0f;
        for (int i = s.first; i <= s.last; i++) {
            // Clamped into the zero border: float rounding at the ends of the
            // exact range must not step outside it.
            const float pa = std::clamp(s.o_a + float(i) * s.rt_a, -1.0f, s.top_a);
            const float pb = std::clamp(s.o_b + float(i) * s.rt_b, -1.0f, s.top_b);
            const float fa = std::floor(pa), fb = std::floor(pb);
            const float wa = weight<K>(pa - fa), wb = weight<K>(pb - fb);
            const float *v = base + i * s.stride_m + int(fa) * s.stride_a + int(fb) * s.stride_b;
            acc += wa * (wb * v[0] + (1.0f - wb) * v[s.stride_b]) +
                   (1.0f - wa) * (wb * v[s.stride_a] + (1.0f - wb) * v[s.stride_a + s.stride_b]);
        }
        return acc * s.step_mm;
    }

    template <Kernel K>
    void project() {
        const int64_t n_views = scene.n_angles(), rows = scene.detector.rows, cols = scene.detector.cols;
        const bool cone = scene.beam == BeamKind::cone;
        const std::vector<DetectorView> views = detector_views(scene, n);
        // A detector column at a time, rows innermost: in circular scans
        // adjacent rows step along z, the volume's fastest axis, so successive
        // rays read the same cache lines.
#pragma omp parallel for schedule(dynamic, 4) collapse(2)
        for (int64_t k = 0; k < n_views; k++)
            for (int64_t col = 0; col < cols; col++) {
                const DetectorView &w = views[size_t(k)];
                for (int64_t row = 0; row < rows; row++) {
                    std::array<double, 3> pixel{}, r{};
                    for (int d = 0; d < 3; d++) pixel[d] = w.p00[d] + double(col) * w.u[d] + double(row) * w.v[d];
                    for (int d = 0; d < 3; d++) r[d] = cone ? pixel[d] - w.first[d] : w.first[d];
                    out.at(k, row, col) = integrate<K>(setup(cone ? w.first : pixel, r, cone));
                }
            }
    }
};

PlainLoopProjector::PlainLoopProjector(const Volume &volume, const Scene &scene, const std::string &model)
    : state_(std::make_unique<State>()) {
    State &s = *state_;
    s.kernel = parse_model(model);
    validate_scene(scene);
    if (volume.shape != scene.volume.shape) throw Error("plain loop: volume shape does not match the scene's grid");
    s.scene = scene;
    s.n = volume.shape;
    const int64_t pz = s.n[2] + 3, py = s.n[1] + 3, px = s.n[0] + 3;
    if (px * py * pz > (int64_t(1) << 31)) throw Error("plain loop: volume too large for 32-bit indexing");
    s.stride = {int(py * pz), int(pz), 1};
    s.padded.assign(size_t(px * py * pz), 0.0f);
    for (int64_t x = 0; x < s.n[0]; x++)
        for (int64_t y = 0; y < s.n[1]; y++)
            for (int64_t z = 0; z < s.n[2]; z++)
                s.padded[size_t((x + 1) * s.stride[0] + (y + 1) * s.stride[1] + z + 1)] = volume.at(x, y, z);
    s.out = Projections(scene.n_angles(), scene.detector.rows, scene.detector.cols);
}

PlainLoopProjector::~PlainLoopProjector() = default;

void PlainLoopProjector::run() {
    if (state_->kernel == Kernel::lin) state_->project<Kernel::lin>();
    else state_->project<Kernel::spl>();
}

const Projections &PlainLoopProjector::result() const {
    return state_->out;
}

Projections plain_loop_forward(const Volume &volume, const Scene &scene, const std::string &model) {
    PlainLoopProjector p(volume, scene, model);
    p.run();
    return p.result();
}

}  // namespace gjp
