// The hand-written SIMD baseline of GJP-lin for the column-shared case
// (hand_simd.h). Compiled without -march=native: the kernels carry their own
// target attributes and are picked at run time.
#include "hand_simd.h"

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "detector_views.h"
#include "gjp/column_shared_blocks.h"
#include "gjp/error.h"
#include "gjp/scene_analysis.h"

namespace gjp {

namespace {

enum class Isa { avx2, avx512 };
enum class Kernel { lin, spl };

bool cpu_runs(Isa isa) {
    __builtin_cpu_init();
    const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    return isa == Isa::avx2 ? avx2 : avx2 && __builtin_cpu_supports("avx512f");
}

const char *isa_name(Isa isa) {
    return isa == Isa::avx2 ? "avx2" : "avx512";
}

Kernel parse_model(const std::string &model) {
    if (model == "gjp-lin") return Kernel::lin;
    if (model == "gjp-spl") return Kernel::spl;
    throw Error("hand SIMD baseline: unknown model '" + model + "' (expected gjp-lin or gjp-spl)");
}

Isa parse_isa(const std::string &isa) {
    if (isa.empty()) {
        if (cpu_runs(Isa::avx512)) return Isa::avx512;
        if (cpu_runs(Isa::avx2)) return Isa::avx2;
        throw Error("hand SIMD baseline: this CPU runs neither AVX-512F nor AVX2 with FMA");
    }
    Isa out;
    if (isa == "avx2") out = Isa::avx2;
    else if (isa == "avx512") out = Isa::avx512;
    else throw Error("hand SIMD baseline: unknown instruction set '" + isa + "' (expected avx2, avx512 or empty)");
    if (!cpu_runs(out))
        throw Error("hand SIMD baseline: this CPU does not run " +
                    std::string(out == Isa::avx2 ? "AVX2 with FMA" : "AVX-512F") + " (isa '" + isa + "')");
    return out;
}

// Weight of the lower neighbour at distance d from it (Eqs. 13, 14), as the plain loop.
template <Kernel K>
inline float weight(float d) {
    if constexpr (K == Kernel::lin) return 1.0f - d;
    else return 1.0f - d * d * (3.0f - 2.0f * d);
}

// Lanes of the widest kernel: the per-column row arrays are padded to it.
constexpr int max_lanes = 16;

// Sampling planes ahead whose volume reads are prefetched: each plane reads
// two rows of the volume along z at a new place (a stride of the driving
// axis away), so the hardware prefetcher cannot see them coming.
constexpr int prefetch_planes = 4;

// One column's work for a kernel: the shared in-plane path and its rows' z parts.
struct ColumnWork {
    const float *vox000 = nullptr;              // voxel (0, 0, 0) of the padded volume
    int stride_m = 0, stride_a = 0;             // along the driving axis, the other in-plane axis
    float o_a = 0, rt_a = 0, top_a = 0;         // in-plane axis: plane-0 position, increment, N_a
    int first = 0, last = -1;                   // sampling planes
    float top_z = 0;                            // N_z
    int nvec = 0, lanes = 0;                    // row vectors of `lanes` rows each
    const float *oz = nullptr, *rtz = nullptr;  // per lane: z at plane 0, z increment
    float *acc = nullptr;                       // per lane: the sum over the planes
    // Two lines (the next plane's is made while the rows read this one's):
    // line[z] for z in [-1, N_z + 1] (line[-1] valid), plus slack above.
    float *line[2] = {nullptr, nullptr};
};

// The scalar part of sampling plane i: the in-plane pair (its two rows of the
// volume along z, the lower one's weight) and the z range the rows read.
struct Plane {
    const float *s0 = nullptr, *s1 = nullptr;
    float wa = 0;
    int z_lo = 0, z_hi = -1;
};

template <Kernel K>
inline Plane plane_at(const ColumnWork &c, int i) {
    Plane p;
    const float fi = float(i);
    // Clamped into the zero border, as the plain loop.
    const float pa = std::clamp(c.o_a + fi * c.rt_a, -1.0f, c.top_a);
    const float fa = std::floor(pa);
    p.wa = weight<K>(pa - fa);
    p.s0 = c.vox000 + i * c.stride_m + int(fa) * c.stride_a;
    p.s1 = p.s0 + c.stride_a;
    // z is monotone over the lanes (ascending, set up so in project()): the
    // first and the last lane bound it (one voxel of margin for rounding).
    const int last_lane = c.nvec * c.lanes - 1;
    const float z_first = std::clamp(c.oz[0] + fi * c.rtz[0], -1.0f, c.top_z);
    const float z_last = std::clamp(c.oz[last_lane] + fi * c.rtz[last_lane], -1.0f, c.top_z);
    p.z_lo = std::max(int(std::floor(z_first)) - 1, -1);
    p.z_hi = std::min(int(std::floor(z_last)) + 2, int(c.top_z) + 1);
    return p;
}

inline void prefetch(const Plane &p) {
    for (int z = p.z_lo; z <= p.z_hi + 15; z += 16) {
        _mm_prefetch(reinterpret_cast<const char *>(p.s0 + z), _MM_HINT_T0);
        _mm_prefetch(reinterpret_cast<const char *>(p.s1 + z), _MM_HINT_T0);
    }
}

// (GCC 12 warns of the intrinsics' own _mm512_undefined_ps(): a known false positive.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

// ---- AVX-512: 16 rows, a 32-float window, _mm512_permutex2var_ps ------------

template <Kernel K>
__attribute__((target("avx512f,avx2,fma"))) void column_avx512(const ColumnWork &c) {
    constexpr int W = 16;
    const __m512 v_lo = _mm512_set1_ps(-1.0f), v_hi = _mm512_set1_ps(c.top_z);
    const __m512 three = _mm512_set1_ps(3.0f), two = _mm512_set1_ps(2.0f);
    const __m512i outside = _mm512_set1_epi32(~(2 * W - 1));  // idx beyond the window's 0 .. 31
    // (Locals: the vector stores may alias anything, the struct's fields included.)
    const float *const oz = c.oz, *const rtz = c.rtz;
    float *const acc = c.acc;
    const int nvec = c.nvec, last = c.last;
    float *line = c.line[0], *line_next = c.line[1];
    // line[z] = w_a V(a0, z) + (1 - w_a) V(a0 + 1, z) over the plane's z range.
    auto make_line = [](const Plane &p, float *out) __attribute__((target("avx512f,avx2,fma"))) {
        const __m512 va = _mm512_set1_ps(p.wa), vb = _mm512_set1_ps(1.0f - p.wa);
        for (int z = p.z_lo; z <= p.z_hi; z += W)
            _mm512_storeu_ps(
                out + z, _mm512_fmadd_ps(va, _mm512_loadu_ps(p.s0 + z), _mm512_mul_ps(vb, _mm512_loadu_ps(p.s1 + z))));
    };
    for (int i = c.first; i < std::min(c.first + prefetch_planes, last + 1); i++) prefetch(plane_at<K>(c, i));
    make_line(plane_at<K>(c, c.first), line);
    for (int i = c.first; i <= last; i++) {
        if (i + prefetch_planes <= last) prefetch(plane_at<K>(c, i + prefetch_planes));
        if (i < last) make_line(plane_at<K>(c, i + 1), line_next);
        // Every row vector of the column at plane i.
        const __m512 vi = _mm512_set1_ps(float(i));
        for (int q = 0; q < nvec; q++) {
            __m512 z = _mm512_fmadd_ps(vi, _mm512_loadu_ps(rtz + q * W), _mm512_loadu_ps(oz + q * W));
            z = _mm512_min_ps(_mm512_max_ps(z, v_lo), v_hi);  // the zero border: adds 0
            const __m512 fz = _mm512_roundscale_ps(z, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
            const __m512 d = _mm512_sub_ps(z, fz);
            // Weight of the upper neighbour, 1 - weight(d).
            __m512 e = d;
            if constexpr (K == Kernel::spl) e = _mm512_mul_ps(_mm512_mul_ps(d, d), _mm512_fnmadd_ps(two, d, three));
            const __m512i iz = _mm512_cvttps_epi32(fz);
            const __m128i iz0 = _mm512_castsi512_si128(iz);
            const int base = _mm_cvtsi128_si32(iz0);
            const __m512i idx = _mm512_sub_epi32(iz, _mm512_broadcastd_epi32(iz0));
            __m512 v0, v1;
            if (_mm512_test_epi32_mask(idx, outside) == 0) {
                // line[base .. base + 31] and line[base + 1 .. base + 32]: the
                // lower and the upper neighbours with the same indices.
                const float *w = line + base;
                v0 = _mm512_permutex2var_ps(_mm512_loadu_ps(w), idx, _mm512_loadu_ps(w + W));
                v1 = _mm512_permutex2var_ps(_mm512_loadu_ps(w + 1), idx, _mm512_loadu_ps(w + 1 + W));
            } else {  // rows too far apart in z for the window
                v0 = _mm512_i32gather_ps(iz, line, 4);
                v1 = _mm512_i32gather_ps(iz, line + 1, 4);
            }
            const __m512 sample = _mm512_fmadd_ps(e, _mm512_sub_ps(v1, v0), v0);
            _mm512_storeu_ps(acc + q * W, _mm512_add_ps(_mm512_loadu_ps(acc + q * W), sample));
        }
        std::swap(line, line_next);
    }
}

#pragma GCC diagnostic pop

// ---- AVX2: 8 rows, a 16-float window, two _mm256_permutevar8x32_ps + blend -----

template <Kernel K>
__attribute__((target("avx2,fma"))) void column_avx2(const ColumnWork &c) {
    constexpr int W = 8;
    const __m256 v_lo = _mm256_set1_ps(-1.0f), v_hi = _mm256_set1_ps(c.top_z);
    const __m256 three = _mm256_set1_ps(3.0f), two = _mm256_set1_ps(2.0f);
    const __m256i outside = _mm256_set1_epi32(~(2 * W - 1));  // idx beyond the window's 0 .. 15
    const float *const oz = c.oz, *const rtz = c.rtz;
    float *const acc = c.acc;
    const int nvec = c.nvec, last = c.last;
    float *line = c.line[0], *line_next = c.line[1];
    auto make_line = [](const Plane &p, float *out) __attribute__((target("avx2,fma"))) {
        const __m256 va = _mm256_set1_ps(p.wa), vb = _mm256_set1_ps(1.0f - p.wa);
        for (int z = p.z_lo; z <= p.z_hi; z += W)
            _mm256_storeu_ps(
                out + z, _mm256_fmadd_ps(va, _mm256_loadu_ps(p.s0 + z), _mm256_mul_ps(vb, _mm256_loadu_ps(p.s1 + z))));
    };
    for (int i = c.first; i < std::min(c.first + prefetch_planes, last + 1); i++) prefetch(plane_at<K>(c, i));
    make_line(plane_at<K>(c, c.first), line);
    for (int i = c.first; i <= last; i++) {
        if (i + prefetch_planes <= last) prefetch(plane_at<K>(c, i + prefetch_planes));
        if (i < last) make_line(plane_at<K>(c, i + 1), line_next);
        const __m256 vi = _mm256_set1_ps(float(i));
        for (int q = 0; q < nvec; q++) {
            __m256 z = _mm256_fmadd_ps(vi, _mm256_loadu_ps(rtz + q * W), _mm256_loadu_ps(oz + q * W));
            z = _mm256_min_ps(_mm256_max_ps(z, v_lo), v_hi);
            const __m256 fz = _mm256_floor_ps(z);
            const __m256 d = _mm256_sub_ps(z, fz);
            __m256 e = d;
            if constexpr (K == Kernel::spl) e = _mm256_mul_ps(_mm256_mul_ps(d, d), _mm256_fnmadd_ps(two, d, three));
            const __m256i iz = _mm256_cvttps_epi32(fz);
            const __m128i iz0 = _mm256_castsi256_si128(iz);
            const int base = _mm_cvtsi128_si32(iz0);
            const __m256i idx = _mm256_sub_epi32(iz, _mm256_broadcastd_epi32(iz0));
            __m256 v0, v1;
            if (_mm256_testz_si256(idx, outside)) {
                // Bit 3 of idx picks the upper half: moved to the sign bit for the blend.
                const __m256 upper = _mm256_castsi256_ps(_mm256_slli_epi32(idx, 28));
                const float *w = line + base;
                v0 = _mm256_blendv_ps(_mm256_permutevar8x32_ps(_mm256_loadu_ps(w), idx),
                                      _mm256_permutevar8x32_ps(_mm256_loadu_ps(w + W), idx), upper);
                v1 = _mm256_blendv_ps(_mm256_permutevar8x32_ps(_mm256_loadu_ps(w + 1), idx),
                                      _mm256_permutevar8x32_ps(_mm256_loadu_ps(w + 1 + W), idx), upper);
            } else {  // rows too far apart in z for the window
                v0 = _mm256_i32gather_ps(line, iz, 4);
                v1 = _mm256_i32gather_ps(line + 1, iz, 4);
            }
            const __m256 sample = _mm256_fmadd_ps(e, _mm256_sub_ps(v1, v0), v0);
            _mm256_storeu_ps(acc + q * W, _mm256_add_ps(_mm256_loadu_ps(acc + q * W), sample));
        }
        std::swap(line, line_next);
    }
}

using ColumnKernel = void (*)(const ColumnWork &);

ColumnKernel pick_kernel(Isa isa, Kernel k) {
    if (isa == Isa::avx512) return k == Kernel::lin ? column_avx512<Kernel::lin> : column_avx512<Kernel::spl>;
    return k == Kernel::lin ? column_avx2<Kernel::lin> : column_avx2<Kernel::spl>;
}

}  // namespace

std::vector<std::string> hand_simd_isas() {
    std::vector<std::string> out;
    for (Isa isa : {Isa::avx512, Isa::avx2})
        if (cpu_runs(isa)) out.push_back(isa_name(isa));
    return out;
}

std::string hand_simd_refusal(const Scene &scene) {
    validate_scene(scene);
    const SceneTraits traits = analyse_scene(scene);
    if (traits.columns_share_in_plane_line) return "";
    const Scene s = relabel_axes(scene, traits.axes);
    bool rows_along_z = true;
    for (const GeometryRow &g : s.views)
        if (g[9] != 0.0 || g[10] != 0.0) rows_along_z = false;
    const std::string why =
        !rows_along_z ? "its detector rows do not step along one volume axis in every view (a tilted detector or a "
                        "trajectory other than a circular or helical scan), so the rays of a detector column do not "
                        "share their in-plane path"
        : traits.drives[2] ? "the axis its detector rows step along drives some rays (|r_z| near or above the in-plane "
                             "component: a cone half-angle near 45 degrees or wider)"
                           : "its detector columns do not share their in-plane line (scene_analysis.h: "
                             "columns_share_in_plane_line)";
    return "hand SIMD baseline: scene '" + scene.name + "' not handled: " + why +
           "; it handles only the column-shared case (circular and helical scans)";
}

struct HandSimdProjector::State {
    Scene scene;  // in the pipelines' axes (rows along z)
    Isa isa;
    std::string isa_text;
    Kernel kernel;
    ColumnKernel column = nullptr;
    std::array<int64_t, 3> n;   // Nx, Ny, Nz (pipeline axes)
    std::array<int, 3> stride;  // padded z-fastest layout
    std::vector<float> padded;  // (x+1, y+1, z+1), zero border: 1 below, 2 above; slack after
    Projections out;

    void project() {
        const VolumeGrid &g = scene.volume;
        const int64_t n_views = scene.n_angles(), rows = scene.detector.rows, cols = scene.detector.cols;
        const bool cone = scene.beam == BeamKind::cone;
        const std::vector<DetectorView> views = detector_views(scene, n);
        const int lanes = isa == Isa::avx512 ? 16 : 8;
        const int nvec = int((rows + lanes - 1) / lanes);
        const int padded_rows = nvec * lanes;
        const float *vox000 = padded.data() + stride[0] + stride[1] + stride[2];
        // Blocks of adjacent columns per task: a column reads half the volume
        // rows its neighbour read (still in L2).
        constexpr int64_t col_block = 32;
        const int64_t col_blocks = (cols + col_block - 1) / col_block;
        const size_t line_size = size_t(n[2] + 3 + 4 * max_lanes);
#pragma omp parallel
        {
            // Per thread: the line (z = -1 at index 0) and the column's rows.
            // (The lanes' arrays 64-byte aligned: whole cache lines per vector.)
            const size_t lanes_total = static_cast<size_t>(padded_rows);
            std::vector<float> line_buf(2 * line_size, 0.0f), lane_buf(3 * lanes_total + 16),
                step(static_cast<size_t>(rows));
            float *const oz =
                reinterpret_cast<float *>((reinterpret_cast<uintptr_t>(lane_buf.data()) + 63) & ~uintptr_t(63));
            float *const rtz = oz + lanes_total, *const acc = rtz + lanes_total;
            ColumnWork c;
            c.vox000 = vox000;
            c.top_z = float(n[2]);
            c.nvec = nvec;
            c.lanes = lanes;
            c.oz = oz;
            c.rtz = rtz;
            c.acc = acc;
            c.line[0] = line_buf.data() + 1;
            c.line[1] = line_buf.data() + line_size + 1;
            // Past 16 MiB of volume a block of columns goes through all views
            // in turn: successive views read nearly the same volume rows, from
            // the cache (S256, 360 views, Zen 5 VM: 2.25-2.53 ms per projection
            // against 2.92-3.15 with the views outer). The Halide schedules
            // order their tasks alike (schedules/cpu_simd.h).
            const bool views_inner = n[0] * n[1] * n[2] > column_shared_cached_volume_voxels;
#pragma omp for schedule(dynamic, 1)
            for (int64_t task = 0; task < n_views * col_blocks; task++) {
                const int64_t k = views_inner ? task % n_views : task / col_blocks;
                const int64_t cb = views_inner ? task / n_views : task % col_blocks;
                const DetectorView &w = views[size_t(k)];
                // Rows in lanes with z ascending: reversed where v_z < 0.
                const bool reversed = w.v[2] < 0.0;
                for (int64_t col = cb * col_block; col < std::min(cols, (cb + 1) * col_block); col++) {
                    // The column's in-plane path (the same for every row: v has no x, y part).
                    std::array<double, 3> pixel{}, r{}, a{};
                    for (int d = 0; d < 3; d++) pixel[d] = w.p00[d] + double(col) * w.u[d];
                    for (int d = 0; d < 3; d++) {
                        r[d] = cone ? pixel[d] - w.first[d] : w.first[d];
                        a[d] = cone ? w.first[d] : pixel[d];
                    }
                    const int m = std::abs(r[1]) > std::abs(r[0]) ? 1 : 0, ka = 1 - m;
                    c.first = 0;
                    c.last = -1;
                    if (r[m] != 0.0) {
                        const double rt_a = r[ka] / r[m], o_a = a[ka] - a[m] * rt_a;
                        // Exact range as the plain loop's, less its z part (clamped instead).
                        double lo = 0.0, hi = double(n[m] - 1);
                        bool none = false;
                        if (rt_a == 0.0) {
                            none = o_a < -1.0 || o_a > double(n[ka]);
                        } else {
                            const double t0 = (-1.0 - o_a) / rt_a, t1 = (double(n[ka]) - o_a) / rt_a;
                            lo = std::max(lo, std::min(t0, t1));
                            hi = std::min(hi, std::max(t0, t1));
                        }
                        if (cone) {
                            lo = std::max(lo, std::min(a[m], a[m] + r[m]));
                            hi = std::min(hi, std::max(a[m], a[m] + r[m]));
                        }
                        if (!none && hi >= lo) {
                            c.first = int(std::ceil(lo));
                            c.last = int(std::floor(hi));
                            c.stride_m = stride[m];
                            c.stride_a = stride[ka];
                            c.o_a = float(o_a);
                            c.rt_a = float(rt_a);
                            c.top_a = float(n[ka]);
                            // Each row's z: plane-0 position, increment, |rt| in mm.
                            for (int64_t row = 0; row < rows; row++) {
                                const double pz = pixel[2] + double(row) * w.v[2];
                                const double rz = cone ? pz - w.first[2] : w.first[2];
                                const double az = cone ? w.first[2] : pz;
                                const double rt_z = rz / r[m], o_z = az - a[m] * rt_z;
                                const size_t lane = size_t(reversed ? rows - 1 - row : row);
                                oz[lane] = float(o_z);
                                rtz[lane] = float(rt_z);
                                const double sa = rt_a * g.spacing[ka], sz = rt_z * g.spacing[2];
                                step[size_t(row)] = float(std::sqrt(g.spacing[m] * g.spacing[m] + sa * sa + sz * sz));
                            }
                            // Padding lanes repeat the last row's z (the window stays small).
                            for (int lane = int(rows); lane < padded_rows; lane++) {
                                oz[size_t(lane)] = oz[size_t(rows - 1)];
                                rtz[size_t(lane)] = rtz[size_t(rows - 1)];
                            }
                        }
                    }
                    std::fill(acc, acc + lanes_total, 0.0f);
                    if (c.last >= c.first) column(c);
                    for (int64_t row = 0; row < rows; row++) {
                        const size_t lane = size_t(reversed ? rows - 1 - row : row);
                        out.at(k, row, col) = c.last >= c.first ? acc[lane] * step[size_t(row)] : 0.0f;
                    }
                }
            }
        }
    }
};

HandSimdProjector::HandSimdProjector(const Volume &volume, const Scene &scene, const std::string &isa,
                                     const std::string &model)
    : state_(std::make_unique<State>()) {
    State &s = *state_;
    s.kernel = parse_model(model);
    s.isa = parse_isa(isa);
    s.isa_text = isa_name(s.isa);
    s.column = pick_kernel(s.isa, s.kernel);
    if (volume.shape != scene.volume.shape)
        throw Error("hand SIMD baseline: volume shape does not match the scene's grid");
    const std::string why = hand_simd_refusal(scene);  // validates the scene
    if (!why.empty()) throw Error(why);
    // The pipelines' axes: rows along z (a scan about x or y relabelled).
    const AxisOrder axes = analyse_scene(scene).axes;
    s.scene = relabel_axes(scene, axes);
    s.n = s.scene.volume.shape;
    const int64_t pz = s.n[2] + 3, py = s.n[1] + 3, px = s.n[0] + 3;
    if (px * py * pz > (int64_t(1) << 31) - 1024)
        throw Error("hand SIMD baseline: volume too large for 32-bit indexing");
    s.stride = {int(py * pz), int(pz), 1};
    // Slack after the last voxel: the line's vector loads run up to a vector past z = N_z + 1.
    s.padded.assign(size_t(px * py * pz + 4 * max_lanes), 0.0f);
    for (int64_t x = 0; x < s.n[0]; x++)
        for (int64_t y = 0; y < s.n[1]; y++)
            for (int64_t z = 0; z < s.n[2]; z++) {
                const std::array<int64_t, 3> wv = axes.to_world(std::array<int64_t, 3>{x, y, z});
                s.padded[size_t((x + 1) * s.stride[0] + (y + 1) * s.stride[1] + z + 1)] =
                    volume.at(wv[0], wv[1], wv[2]);
            }
    s.out = Projections(scene.n_angles(), scene.detector.rows, scene.detector.cols);
}

HandSimdProjector::~HandSimdProjector() = default;

void HandSimdProjector::run() {
    state_->project();
}

const Projections &HandSimdProjector::result() const {
    return state_->out;
}

const std::string &HandSimdProjector::isa() const {
    return state_->isa_text;
}

Projections hand_simd_forward(const Volume &volume, const Scene &scene, const std::string &isa,
                              const std::string &model) {
    HandSimdProjector p(volume, scene, isa, model);
    p.run();
    return p.result();
}

}  // namespace gjp
