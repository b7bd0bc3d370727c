// gjp._gjp: the runtime's plans and methods for Python (python/gjp/ wraps it).
//
// Arrays arrive as nanobind ndarrays (numpy, torch CPU tensors, any DLPack
// producer) and are used where they lie: forward projections are written
// straight into the caller's output array, volumes are read from (and
// backprojections written to) the caller's arrays through one conversion to
// the plans' native layout. The GIL is released while pipelines run; the
// plans are const and safe to call from several threads.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "gjp/analytic.h"
#include "gjp/error.h"
#include "gjp/library_loader.h"
#include "gjp/phantom.h"
#include "gjp/plan.h"
#include "gjp/reconstruction.h"
#include "gjp/registry.h"
#include "gjp/scene.h"
#include "scene_compiler.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using InArray = nb::ndarray<nb::ro, nb::device::cpu>;
using OutArray = nb::ndarray<nb::device::cpu>;

std::string shape_text(const std::vector<int64_t> &shape) {
    std::string s = "(";
    for (size_t i = 0; i < shape.size(); i++) s += (i ? ", " : "") + std::to_string(shape[i]);
    return s + (shape.size() == 1 ? ",)" : ")");
}

template <typename Array>
std::vector<int64_t> shape_of(const Array &a) {
    std::vector<int64_t> s(a.ndim());
    for (size_t i = 0; i < a.ndim(); i++) s[i] = int64_t(a.shape(i));
    return s;
}

std::string dtype_text(const nb::dlpack::dtype &t) {
    const char *kinds[] = {"int", "uint", "float", "opaque", "bfloat", "complex", "bool"};
    const std::string kind = t.code < 7 ? kinds[t.code] : "type code " + std::to_string(t.code);
    return kind == "bool" ? kind : kind + std::to_string(t.bits);
}

// The array's data when it is a C-contiguous float32 (or float64) array of
// `shape`; else a gjp.Error (a ValueError) naming what was expected.
template <typename T, typename Array>
T *checked_data(const Array &a, const std::vector<int64_t> &shape, const std::string &what) {
    const char *type = sizeof(T) == 4 ? "float32" : "float64";
    if (a.dtype() != nb::dtype<T>())
        throw gjp::Error(what + " must be a " + type + " array, got " + dtype_text(a.dtype()) +
                         " (convert with .astype(np." + type + "))");
    if (shape_of(a) != shape)
        throw gjp::Error(what + " must have shape " + shape_text(shape) + ", got " + shape_text(shape_of(a)));
    int64_t expected = 1;
    for (size_t i = shape.size(); i-- > 0;) {
        if (shape[i] > 1 && a.stride(i) != expected)
            throw gjp::Error(what + " must be C-contiguous (use np.ascontiguousarray or .contiguous())");
        expected *= shape[i];
    }
    // (Inputs arrive read-only; the callers keep them const.)
    return static_cast<T *>(const_cast<void *>(static_cast<const void *>(a.data())));
}

gjp::Scene make_scene(const std::string &beam, const InArray &vectors, const std::array<int64_t, 3> &shape,
                      const std::array<double, 3> &spacing, const std::array<double, 3> &offset, int64_t rows,
                      int64_t cols) {
    gjp::Scene scene;
    scene.name = "python";
    scene.beam = gjp::parse_beam_kind(beam);
    scene.volume.shape = shape;
    scene.volume.spacing = spacing;
    scene.volume.offset = offset;
    scene.detector = {rows, cols};
    if (vectors.ndim() != 2 || vectors.shape(1) != 12)
        throw gjp::Error("geometry vectors must have shape (n_views, 12), got " + shape_text(shape_of(vectors)));
    const int64_t n = int64_t(vectors.shape(0));
    const double *v = checked_data<double>(vectors, {n, 12}, "geometry vectors");
    scene.views.resize(size_t(n));
    for (int64_t k = 0; k < n; k++) std::memcpy(scene.views[size_t(k)].data(), v + 12 * k, 12 * sizeof(double));
    gjp::validate_scene(scene);
    return scene;
}

// A float64 (n, 12) numpy array of geometry rows.
nb::ndarray<nb::numpy, double> rows_array(const std::vector<gjp::GeometryRow> &rows) {
    auto *data = new std::vector<double>(rows.size() * 12);
    for (size_t k = 0; k < rows.size(); k++) std::memcpy(data->data() + 12 * k, rows[k].data(), 12 * sizeof(double));
    nb::capsule owner(data, [](void *p) noexcept { delete static_cast<std::vector<double> *>(p); });
    return nb::ndarray<nb::numpy, double>(data->data(), {rows.size(), size_t(12)}, owner);
}

// [] from Python: all views (the plans check the indices themselves).
gjp::ViewSubset view_list(const std::vector<int64_t> &views, int64_t n_angles) {
    return views.empty() ? gjp::all_views(n_angles) : views;
}

// One scene through a forward model and its backprojector: gjp.Projector.
class Projector {
public:
    Projector(gjp::Scene scene, const std::string &model, const std::string &backend, const std::string &library)
        : scene_(std::move(scene)),
          forward_(library.empty() ? gjp::find_variant({gjp::parse_kind<gjp::Model>(model), scene_,
                                                        gjp::parse_kind<gjp::Backend>(backend)})
                                   : gjp::load_library(library)),
          backward_(gjp::default_backprojector(forward_.model, scene_, forward_.backend)),
          pair_(scene_, forward_, backward_) {}

    const gjp::Scene &scene() const { return scene_; }
    const gjp::ProjectorPair &pair() const { return pair_; }
    std::vector<int64_t> volume_shape() const {  // (nz, ny, nx)
        const auto &s = scene_.volume.shape;
        return {s[2], s[1], s[0]};
    }
    std::vector<int64_t> projection_shape(int64_t n_views) const {
        return {n_views, scene_.detector.rows, scene_.detector.cols};
    }

    void forward(const InArray &x, OutArray &out, const std::vector<int64_t> &views) const {
        const gjp::ViewSubset v = view_list(views, scene_.n_angles());
        const float *volume = checked_data<float>(x, volume_shape(), "volume");
        float *projections = checked_data<float>(out, projection_shape(int64_t(v.size())), "out");
        nb::gil_scoped_release unlocked;
        std::vector<float> native(pair_.layout().size());
        pair_.layout().from_file_layout(volume, native.data());
        pair_.forward(native.data(), v, projections);
    }

    void backward(const InArray &y, OutArray &out, const std::vector<int64_t> &views) const {
        const gjp::ViewSubset v = view_list(views, scene_.n_angles());
        const float *projections = checked_data<float>(y, projection_shape(int64_t(v.size())), "projections");
        float *volume = checked_data<float>(out, volume_shape(), "out");
        nb::gil_scoped_release unlocked;
        std::vector<float> native = pair_.layout().zeros();
        pair_.backward(projections, v, native.data());
        pair_.layout().to_file_layout(native.data(), volume);
    }

    std::string forward_variant() const { return forward_.name; }
    std::string backward_variant() const { return backward_.name; }
    std::string model() const { return gjp::to_string(forward_.model); }
    std::string backend() const { return gjp::to_string(forward_.backend); }
    std::string form() const { return gjp::to_string(forward_.form); }
    std::string isa() const { return gjp::to_string(forward_.isa); }

private:
    gjp::Scene scene_;
    const gjp::Variant &forward_;
    const gjp::Variant &backward_;
    gjp::ProjectorPair pair_;
};

gjp::Projections projections_of(const Projector &p, const InArray &y) {
    const auto shape = p.projection_shape(p.scene().n_angles());
    const float *data = checked_data<float>(y, shape, "projections");
    gjp::Projections b;
    b.n_angles = shape[0];
    b.rows = shape[1];
    b.cols = shape[2];
    b.data.assign(data, data + b.n_angles * b.rows * b.cols);
    return b;
}

void copy_volume(const gjp::Volume &v, OutArray &out) {
    float *dst = checked_data<float>(out, {v.shape[2], v.shape[1], v.shape[0]}, "out");
    std::memcpy(dst, v.data.data(), v.data.size() * sizeof(float));
}

// SIRT, SART, OS-SART, CGLS or FDK of `y` into `out`; callback(iteration,
// residual, seconds) after each iteration (with the GIL held). Returns the
// history as (iteration, residual, seconds) triples.
std::vector<std::array<double, 3>> reconstruct(const Projector &p, const InArray &y, OutArray &out,
                                               const std::string &algorithm, int iterations, double relaxation,
                                               int64_t subsets, bool nonnegative, const std::string &filter,
                                               const std::function<void(int, double, double)> &callback) {
    const gjp::Projections b = projections_of(p, y);
    checked_data<float>(out, p.volume_shape(), "out");
    std::vector<std::array<double, 3>> history;
    gjp::Volume x;
    if (algorithm == "fdk") {
        nb::gil_scoped_release unlocked;
        x = gjp::fdk(b, p.scene(),
                     gjp::FdkOptions{gjp::parse_filter_window(filter), gjp::parse_kind<gjp::Backend>(p.backend())});
    } else {
        if (algorithm != "sirt" && algorithm != "sart" && algorithm != "os-sart" && algorithm != "cgls")
            throw gjp::Error("algorithm must be 'sart', 'os-sart', 'sirt', 'cgls' or 'fdk', got '" + algorithm + "'");
        if (iterations < 1) throw gjp::Error("iterations must be >= 1, got " + std::to_string(iterations));
        gjp::IterativeOptions o;
        o.iterations = iterations;
        o.relaxation = relaxation;
        o.nonnegative = nonnegative;
        const int64_t n = p.scene().n_angles();
        o.subsets = algorithm == "sart"      ? n
                    : algorithm == "os-sart" ? (subsets > 0 ? subsets : std::min<int64_t>(10, n))
                                             : 1;
        o.progress = [&](const gjp::IterationReport &r) {
            history.push_back({double(r.iteration), r.residual, r.seconds});
            if (callback) {
                nb::gil_scoped_acquire locked;
                callback(r.iteration, r.residual, r.seconds);
            }
        };
        nb::gil_scoped_release unlocked;
        const gjp::IterativeResult r = algorithm == "cgls"   ? gjp::cgls(p.pair(), b, o)
                                       : algorithm == "sirt" ? gjp::sirt(p.pair(), b, o)
                                                             : gjp::os_sart(p.pair(), b, o);
        x = r.volume;
    }
    copy_volume(x, out);
    return history;
}

}  // namespace

NB_MODULE(_gjp, m) {
    m.doc() = "gjp's C++ runtime (use the gjp package, which wraps it)";
    nb::exception<gjp::Error>(m, "Error", PyExc_ValueError);

    m.def(
        "named_scene",
        [](const std::string &name) {
            const gjp::Scene s = gjp::named_scene(name);
            return nb::make_tuple(std::string(gjp::to_string(s.beam)), rows_array(s.views), s.volume.shape,
                                  s.volume.spacing, s.volume.offset, s.detector.rows, s.detector.cols);
        },
        "name"_a);
    m.def(
        "circular_cone_rows",
        [](double sod, double sdd, double du, double dv, int64_t n, double arc) {
            if (n < 1) throw gjp::Error("n_angles must be >= 1, got " + std::to_string(n));
            return rows_array(gjp::circular_cone_rows(sod, sdd, du, dv, n, arc));
        },
        "sod"_a, "sdd"_a, "du"_a, "dv"_a, "n_angles"_a, "arc_degrees"_a = 360.0);

    m.def(
        "shepp_logan",
        [](const std::array<int64_t, 3> &shape, int supersample, OutArray &out) {
            if (supersample < 1) throw gjp::Error("supersample must be >= 1");
            gjp::VolumeGrid grid;
            grid.shape = shape;
            checked_data<float>(out, {shape[2], shape[1], shape[0]}, "out");
            gjp::Volume v;
            {
                nb::gil_scoped_release unlocked;
                v = gjp::shepp_logan(grid, supersample);
            }
            copy_volume(v, out);
        },
        "shape"_a, "supersample"_a, "out"_a);

    m.def(
        "analytic",
        [](const std::string &beam, const InArray &vectors, const std::array<int64_t, 3> &shape,
           const std::array<double, 3> &spacing, const std::array<double, 3> &offset, int64_t rows, int64_t cols,
           int subpixels, OutArray &out) {
            const gjp::Scene s = make_scene(beam, vectors, shape, spacing, offset, rows, cols);
            float *dst = checked_data<float>(out, {s.n_angles(), rows, cols}, "out");
            nb::gil_scoped_release unlocked;
            const gjp::Projections p = gjp::analytic_projections(s, subpixels);
            std::memcpy(dst, p.data.data(), p.data.size() * sizeof(float));
        },
        "beam"_a, "vectors"_a, "shape"_a, "spacing"_a, "offset"_a, "rows"_a, "cols"_a, "subpixels"_a, "out"_a);

    nb::class_<Projector>(m, "Projector")
        .def(
            "__init__",
            [](Projector *self, const std::string &beam, const InArray &vectors, const std::array<int64_t, 3> &shape,
               const std::array<double, 3> &spacing, const std::array<double, 3> &offset, int64_t rows, int64_t cols,
               const std::string &model, const std::string &backend, const std::string &library) {
                new (self)
                    Projector(make_scene(beam, vectors, shape, spacing, offset, rows, cols), model, backend, library);
            },
            "beam"_a, "vectors"_a, "shape"_a, "spacing"_a, "offset"_a, "rows"_a, "cols"_a, "model"_a, "backend"_a,
            "library"_a)
        .def("forward", &Projector::forward, "x"_a, "out"_a, "views"_a)
        .def("backward", &Projector::backward, "y"_a, "out"_a, "views"_a)
        .def_prop_ro("forward_variant", &Projector::forward_variant)
        .def_prop_ro("backward_variant", &Projector::backward_variant)
        .def_prop_ro("model", &Projector::model)
        .def_prop_ro("backend", &Projector::backend)
        .def_prop_ro("form", &Projector::form)
        .def_prop_ro("isa", &Projector::isa);

    m.def("reconstruct", &reconstruct, "projector"_a, "y"_a, "out"_a, "algorithm"_a, "iterations"_a, "relaxation"_a,
          "subsets"_a, "nonnegative"_a, "filter"_a, "callback"_a.none());

    m.def(
        "compile",
        [](const std::string &beam, const InArray &vectors, const std::array<int64_t, 3> &shape,
           const std::array<double, 3> &spacing, const std::array<double, 3> &offset, int64_t rows, int64_t cols,
           const std::string &model, const std::string &target, const std::string &tuning_file,
           const std::string &directory) {
            gjp::SceneFile sf;
            sf.scene = make_scene(beam, vectors, shape, spacing, offset, rows, cols);
            sf.model = gjp::parse_kind<gjp::Model>(model);
            sf.targets = {target};
            const gjp::VariantRequest request = gjp::scene_variant_request(
                sf, target, tuning_file.empty() ? gjp::default_tuning_file() : tuning_file, "");
            nb::gil_scoped_release unlocked;
            return gjp::compile_variant(request, directory).dir;
        },
        "beam"_a, "vectors"_a, "shape"_a, "spacing"_a, "offset"_a, "rows"_a, "cols"_a, "model"_a, "target"_a,
        "tuning_file"_a, "directory"_a);

    m.def("model_names", [] {
        std::vector<std::string> names;
        for (const gjp::Model model : gjp::model_names()) names.push_back(gjp::to_string(model));
        return names;
    });
    m.def("widest_cpu_isa", [] { return gjp::to_string(gjp::widest_cpu_isa()); });
}
