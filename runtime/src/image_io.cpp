// Volume and projection files (docs/conventions.md layouts): .raw, .tif/.tiff, .exr, and
// 8-bit PNG previews. Writes go to a temporary file beside the target and are
// renamed into place.

#include "gjp/image_io.h"

#include <sys/stat.h>
#include <unistd.h>

#include <dlfcn.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "file_commit.h"
#include "gjp/error.h"
#include "image_codec.h"

namespace gjp {
namespace {

namespace fs = std::filesystem;
using detail::extension_of;
using detail::os_error;

const char *const kSupported = ".raw, .tif, .tiff, .exr";

enum class Format { raw, tiff, exr };

std::string lower(std::string s) {
    for (char &c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

Format format_of(const std::string &path) {
    const std::string ext = lower(extension_of(path));
    if (ext == ".raw") return Format::raw;
    if (ext == ".tif" || ext == ".tiff") return Format::tiff;
    if (ext == ".exr") return Format::exr;
    throw Error(path + ": unsupported file extension '" + extension_of(path) + "' (supported: " + kSupported + ")");
}

std::string shape_text(int64_t a, int64_t b, int64_t c) {
    return std::to_string(a) + "x" + std::to_string(b) + "x" + std::to_string(c);
}

bool host_is_little_endian() {
    const uint32_t one = 1;
    unsigned char first;
    std::memcpy(&first, &one, 1);
    return first == 1;
}

void byte_swap(std::vector<float> &v) {
    for (float &f : v) {
        uint32_t u;
        std::memcpy(&u, &f, 4);
        u = (u >> 24) | ((u >> 8) & 0xff00u) | ((u << 8) & 0xff0000u) | (u << 24);
        std::memcpy(&f, &u, 4);
    }
}

// A stack of `n` images of `height` x `width` floats, width fastest: a volume
// (n = Nz, height = Ny, width = Nx) or projections (n_angles, rows, cols).
struct Stack {
    int64_t n = 0, height = 0, width = 0;
    std::vector<float> data;
};

// What the caller names the axes, for messages.
struct Naming {
    const char *what;  // "volume", "projections"
    bool volume;       // shape text Nx x Ny x Nz vs n x rows x cols
    std::string text(int64_t n, int64_t h, int64_t w) const {
        return volume ? shape_text(w, h, n) : shape_text(n, h, w);
    }
};

// ----------------------------------------------------------------- raw ----

Stack read_raw(const std::string &path, int64_t n, int64_t h, int64_t w, const Naming &nm) {
    if (n <= 0 || h <= 0 || w <= 0)
        throw Error(path + ": a .raw " + nm.what + " needs its shape (" +
                    (nm.volume ? "Nx, Ny, Nz" : "n_angles, rows, cols") + ", all positive); got " + nm.text(n, h, w));
    struct stat st;
    if (::stat(path.c_str(), &st) != 0) throw Error("cannot read " + path + ": " + os_error(errno));
    if (!S_ISREG(st.st_mode)) throw Error("cannot read " + path + ": not a regular file");
    const uint64_t count = static_cast<uint64_t>(n) * h * w;
    const uint64_t expected = count * 4;
    const uint64_t actual = static_cast<uint64_t>(st.st_size);
    if (actual != expected)
        throw Error(path + ": size " + std::to_string(actual) + " bytes does not match shape " + nm.text(n, h, w) +
                    " (" + std::to_string(expected) + " bytes of float32)");
    std::FILE *f = std::fopen(path.c_str(), "rb");
    if (!f) throw Error("cannot read " + path + ": " + os_error(errno));
    Stack s{n, h, w, std::vector<float>(static_cast<size_t>(count))};
    errno = 0;
    const size_t got = std::fread(s.data.data(), 4, s.data.size(), f);
    const int err = errno;
    const bool failed = std::ferror(f) != 0;
    std::fclose(f);
    if (got != s.data.size())
        throw Error("cannot read " + path + ": " + (failed ? os_error(err) : std::string("file ended early")) +
                    " (read " + std::to_string(got * 4) + " of " + std::to_string(expected) + " bytes)");
    if (!host_is_little_endian()) byte_swap(s.data);
    return s;
}

void write_raw(const std::string &path, const float *data, size_t count) {
    detail::UnfinishedFile tmp(path, extension_of(path));
    std::FILE *f = std::fopen(tmp.path().c_str(), "wb");
    if (!f) throw Error("cannot write " + path + ": " + os_error(errno));
    bool ok = true;
    int err = 0;
    if (host_is_little_endian()) {
        ok = std::fwrite(data, 4, count, f) == count;
    } else {
        std::vector<float> swapped(data, data + count);
        byte_swap(swapped);
        ok = std::fwrite(swapped.data(), 4, count, f) == count;
    }
    if (!ok) err = errno;
    if (ok && std::fflush(f) != 0) {
        ok = false;
        err = errno;
    }
    if (std::fclose(f) != 0 && ok) {
        ok = false;
        err = errno;
    }
    if (!ok) throw Error("cannot write " + path + ": " + os_error(err));
    tmp.commit();
}

// ------------------------------------------------ the image codec module ----

// The codec's entry points (image_codec.h), from libgjp_image_codec.so,
// opened on the first image file of the process.
struct Codec {
    decltype(&gjp_image_codec_probe) probe = nullptr;
    decltype(&gjp_image_codec_read) read = nullptr;
    decltype(&gjp_image_codec_write) write = nullptr;
    decltype(&gjp_image_codec_write_grey8) write_grey8 = nullptr;
    std::string problem;  // why it could not be opened; "" when it was
};

// Where the module is looked for, in order: $GJP_IMAGE_CODEC; the library
// search path (LD_LIBRARY_PATH, the executable's RUNPATH: the installed gjp
// and the package's consumers carry lib/gjp in theirs); the build tree.
Codec open_codec() {
    Codec c;
#if GJP_WITH_OPENIMAGEIO
    std::vector<std::string> candidates;
    if (const char *env = std::getenv("GJP_IMAGE_CODEC"); env && *env) candidates.push_back(env);
    candidates.push_back("libgjp_image_codec.so");
#ifdef GJP_IMAGE_CODEC_BUILD_PATH
    candidates.push_back(GJP_IMAGE_CODEC_BUILD_PATH);
#endif
    std::string tried;
    for (const std::string &candidate : candidates) {
        void *module = ::dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!module) {
            const char *why = ::dlerror();
            tried += "\n  " + candidate + ": " + (why ? why : "not found");
            continue;
        }
        auto version =
            reinterpret_cast<decltype(&gjp_image_codec_abi_version)>(::dlsym(module, "gjp_image_codec_abi_version"));
        if (!version || version() != gjp_image_codec_abi) {
            tried += "\n  " + candidate + ": another version of the codec";
            ::dlclose(module);
            continue;
        }
        c.probe = reinterpret_cast<decltype(c.probe)>(::dlsym(module, "gjp_image_codec_probe"));
        c.read = reinterpret_cast<decltype(c.read)>(::dlsym(module, "gjp_image_codec_read"));
        c.write = reinterpret_cast<decltype(c.write)>(::dlsym(module, "gjp_image_codec_write"));
        c.write_grey8 = reinterpret_cast<decltype(c.write_grey8)>(::dlsym(module, "gjp_image_codec_write_grey8"));
        if (c.probe && c.read && c.write && c.write_grey8) return c;
        tried += "\n  " + candidate + ": lacks the codec's functions";
        ::dlclose(module);
    }
    c.problem = "the image codec module (libgjp_image_codec.so, OpenImageIO) could not be opened; tried:" + tried +
                "\n(set GJP_IMAGE_CODEC to its path, or use .raw files)";
#else
    // A build without OpenImageIO (GJP_WITH_OPENIMAGEIO=OFF, e.g. the GPU kit).
    c.problem =
        "gjp was built without OpenImageIO (GJP_WITH_OPENIMAGEIO=OFF); use .raw files (float32, with the "
        "shape given on the command line) or a build with OpenImageIO";
#endif
    return c;
}

const Codec &codec(const std::string &path, const char *verb) {
    static const Codec c = open_codec();
    if (!c.problem.empty()) throw Error("cannot " + std::string(verb) + " " + path + ": " + c.problem);
    return c;
}

constexpr size_t kMessageSize = 2048;

// Checks that path is a regular .tif/.exr file of n images of h x w (any
// shape where all three are 0) and returns the codec and the shape found.
const Codec &probe_oiio(const std::string &path, int64_t &n, int64_t &h, int64_t &w, const Naming &nm) {
    {
        struct stat st;
        if (::stat(path.c_str(), &st) != 0) throw Error("cannot read " + path + ": " + os_error(errno));
        if (!S_ISREG(st.st_mode)) throw Error("cannot read " + path + ": not a regular file");
    }
    const Codec &c = codec(path, "read");
    char err[kMessageSize] = "";
    int64_t count = 0, height = 0, width = 0;
    if (!c.probe(path.c_str(), &count, &height, &width, err, sizeof err)) throw Error(err);
    const bool check = n != 0 || h != 0 || w != 0;
    if (check && (n != count || h != height || w != width))
        throw Error(path + ": expected " + nm.what + " of shape " + nm.text(n, h, w) + ", found " +
                    nm.text(count, height, width));
    n = count, h = height, w = width;
    return c;
}

Stack read_oiio(const std::string &path, int64_t n, int64_t h, int64_t w, const Naming &nm) {
    const Codec &c = probe_oiio(path, n, h, w, nm);
    char err[kMessageSize] = "";
    Stack s{n, h, w, std::vector<float>(static_cast<size_t>(n * h * w))};
    if (!c.read(path.c_str(), s.data.data(), 0, n, h, w, err, sizeof err)) throw Error(err);
    return s;
}

// image(i): the i-th of the n images, asked for in order (image_codec.h).
void write_oiio(const std::string &path, const std::function<const float *(int64_t)> &image, int64_t n, int64_t h,
                int64_t w, const Naming &nm) {
    // (OpenImageIO's image sizes and counts are ints.)
    if (w > std::numeric_limits<int>::max() || h > std::numeric_limits<int>::max() ||
        n > std::numeric_limits<int>::max())
        throw Error("cannot write " + path + ": shape " + nm.text(n, h, w) + " is too large");
    const Codec &c = codec(path, "write");
    detail::UnfinishedFile tmp(path, extension_of(path));
    char err[kMessageSize] = "";
    const gjp_image_codec_image trampoline = [](void *context, int64_t i) {
        return (*static_cast<const std::function<const float *(int64_t)> *>(context))(i);
    };
    if (!c.write(tmp.path().c_str(), trampoline, const_cast<std::function<const float *(int64_t)> *>(&image), n, h, w,
                 nm.volume ? "slice" : "projection", err, sizeof err))
        throw Error("cannot write " + path + ": " + err);
    tmp.commit();
}

// ------------------------------------------------------------ dispatch ----

Stack read_stack(const std::string &path, int64_t n, int64_t h, int64_t w, const Naming &nm) {
    if (n < 0 || h < 0 || w < 0) throw Error(path + ": negative shape " + nm.text(n, h, w));
    const Format format = format_of(path);
    if (format == Format::raw) return read_raw(path, n, h, w, nm);
    return read_oiio(path, n, h, w, nm);
}

void write_stack(const std::string &path, const float *data, size_t size, int64_t n, int64_t h, int64_t w,
                 const Naming &nm) {
    const Format format = format_of(path);
    if (n <= 0 || h <= 0 || w <= 0)
        throw Error("cannot write " + path + ": empty " + nm.what + " (shape " + nm.text(n, h, w) + ")");
    if (size != static_cast<size_t>(n * h * w))
        throw Error("cannot write " + path + ": " + nm.what + " holds " + std::to_string(size) +
                    " values but its shape " + nm.text(n, h, w) + " needs " + std::to_string(n * h * w));
    if (format == Format::raw) {
        write_raw(path, data, size);
    } else {
        write_oiio(
            path, [&](int64_t i) { return data + size_t(i * h * w); }, n, h, w, nm);
    }
}

const Naming kVolume{"volume", true};
const Naming kProjections{"projections", false};

}  // namespace

Volume read_volume(const std::string &path, std::array<int64_t, 3> shape) {
    Stack s = read_stack(path, shape[2], shape[1], shape[0], kVolume);
    Volume v;
    v.shape = {s.width, s.height, s.n};
    v.data = std::move(s.data);
    return v;
}

VolumePages::VolumePages(const std::string &path, const std::array<int64_t, 3> &shape) : path_(path), shape_(shape) {
    if (format_of(path) == Format::raw)
        throw Error(path + ": a .raw volume is memory-mapped (MappedRawVolume), not read by pages");
    int64_t n = shape[2], h = shape[1], w = shape[0];
    probe_oiio(path, n, h, w, kVolume);
}

void VolumePages::read(int64_t z0, int64_t nz, float *dst) const {
    if (z0 < 0 || nz < 1 || z0 + nz > shape_[2])
        throw Error(path_ + ": planes " + std::to_string(z0) + " .. " + std::to_string(z0 + nz - 1) +
                    " are not within its " + std::to_string(shape_[2]));
    char err[kMessageSize] = "";
    if (!codec(path_, "read").read(path_.c_str(), dst, z0, nz, shape_[1], shape_[0], err, sizeof err)) throw Error(err);
}

void write_volume_planes(const std::string &path, const std::array<int64_t, 3> &shape,
                         const std::function<const float *(int64_t z)> &plane) {
    const int64_t n = shape[2], h = shape[1], w = shape[0];
    if (format_of(path) == Format::raw)
        throw Error("cannot write " + path + " plane by plane: a .raw volume is written through a memory map");
    if (n <= 0 || h <= 0 || w <= 0)
        throw Error("cannot write " + path + ": empty volume (shape " + kVolume.text(n, h, w) + ")");
    write_oiio(path, plane, n, h, w, kVolume);
}

void write_volume(const std::string &path, const Volume &volume) {
    write_stack(path, volume.data.data(), volume.data.size(), volume.shape[2], volume.shape[1], volume.shape[0],
                kVolume);
}

Projections read_projections(const std::string &path, std::array<int64_t, 3> shape) {
    Stack s = read_stack(path, shape[0], shape[1], shape[2], kProjections);
    Projections p;
    p.n_angles = s.n;
    p.rows = s.height;
    p.cols = s.width;
    p.data = std::move(s.data);
    return p;
}

void write_projections(const std::string &path, const Projections &projections) {
    write_stack(path, projections.data.data(), projections.data.size(), projections.n_angles, projections.rows,
                projections.cols, kProjections);
}

void write_png(const std::string &path, const float *image, int64_t rows, int64_t cols, float lo, float hi) {
    if (!image || rows <= 0 || cols <= 0)
        throw Error("cannot write " + path + ": empty image (" + std::to_string(rows) + "x" + std::to_string(cols) +
                    ")");
    if (rows > std::numeric_limits<int>::max() || cols > std::numeric_limits<int>::max())
        throw Error("cannot write " + path + ": image too large");
    const size_t count = static_cast<size_t>(rows * cols);
    double a = lo, b = hi;
    bool mid_grey = false;
    if (!(lo != hi)) {  // lo == hi (or NaN): the image's own finite range
        double mn = std::numeric_limits<double>::infinity(), mx = -mn;
        for (size_t i = 0; i < count; ++i) {
            const float v = image[i];
            if (std::isfinite(v)) {
                mn = std::min(mn, static_cast<double>(v));
                mx = std::max(mx, static_cast<double>(v));
            }
        }
        a = mn;
        b = mx;
        mid_grey = !(mn < mx);
    }
    std::vector<unsigned char> pixels(count);
    const double scale = mid_grey ? 0.0 : 255.0 / (b - a);
    for (size_t i = 0; i < count; ++i) {
        const float v = image[i];
        if (std::isnan(v)) {
            pixels[i] = 0;
        } else if (mid_grey) {
            pixels[i] = std::isinf(v) ? (v > 0 ? 255 : 0) : 128;
        } else {
            double g = (static_cast<double>(v) - a) * scale;
            if (std::isnan(g)) g = 0.0;
            g = std::min(255.0, std::max(0.0, g));
            pixels[i] = static_cast<unsigned char>(std::lround(g));
        }
    }
    const Codec &c = codec(path, "write");
    detail::UnfinishedFile tmp(path, ".png");
    char err[kMessageSize] = "";
    if (!c.write_grey8(tmp.path().c_str(), pixels.data(), rows, cols, err, sizeof err))
        throw Error("cannot write " + path + ": " + err);
    tmp.commit();
}

}  // namespace gjp
