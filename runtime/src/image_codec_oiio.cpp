// The image codec module (image_codec.h) over OpenImageIO: TIFF and EXR
// stacks of float32 images, 8-bit grey PNG previews, each read back once
// written. The checks of shape, the temporary file and its renaming stay in
// image_io.cpp.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "image_codec.h"

namespace {

int fail(char *err, size_t err_size, const std::string &message) {
    if (err && err_size > 0) std::snprintf(err, err_size, "%s", message.c_str());
    return 0;
}

std::string oiio_error(const std::string &local) {
    std::string global = OIIO::geterror();
    std::string msg = local.empty() ? global : (global.empty() ? local : local + "; " + global);
    return msg.empty() ? std::string("unknown OpenImageIO error") : msg;
}

bool is_tiff(const std::string &path) {
    std::string ext = path.substr(std::min(path.size(), path.find_last_of('.')));
    for (char &c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".tif" || ext == ".tiff";
}

// Reads the file just written back, image by image, and compares it with
// what was written: OpenImageIO's TIFF writer reports no error when the
// disk fills or a file-size limit cuts the file short, and would leave a
// truncated file that looks written.
// image(i): the i-th image as written.
template <typename T, typename Image>
bool reads_back_as_written(const std::string &path, const Image &image, int64_t n, int64_t h, int64_t w,
                           OIIO::TypeDesc type, std::string &why) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        why = "the written file cannot be read back (" + oiio_error("") + ")";
        return false;
    }
    const size_t page = static_cast<size_t>(h * w);
    std::vector<T> back(page);
    for (int64_t i = 0; i < n; ++i) {
        const int sub = static_cast<int>(i);
        const bool ok = in->seek_subimage(sub, 0) && in->spec().width == w && in->spec().height == h &&
                        in->spec().nchannels == 1 && in->read_image(sub, 0, 0, 1, type, back.data());
        if (!ok || std::memcmp(back.data(), image(i), page * sizeof(T)) != 0) {
            why = "image " + std::to_string(i) + " of " + std::to_string(n) +
                  " did not read back as written (a full disk or a file-size limit?)";
            (void)in->geterror();
            return false;
        }
    }
    in->close();
    return true;
}

}  // namespace

extern "C" {

int gjp_image_codec_abi_version() {
    return gjp_image_codec_abi;
}

int gjp_image_codec_probe(const char *path_c, int64_t *count_out, int64_t *height_out, int64_t *width_out, char *err,
                          size_t err_size) {
    const std::string path = path_c;
    auto in = OIIO::ImageInput::open(path);
    if (!in) return fail(err, err_size, "cannot read " + path + ": " + oiio_error(""));
    int64_t count = 0, width = 0, height = 0;
    while (in->seek_subimage(static_cast<int>(count), 0)) {
        const OIIO::ImageSpec &spec = in->spec();
        const std::string where = path + " (image " + std::to_string(count) + ")";
        if (spec.deep) return fail(err, err_size, where + ": deep images are not supported");
        if (spec.depth > 1)
            return fail(err, err_size,
                        where + ": 3D images (depth " + std::to_string(spec.depth) +
                            ") are not supported; expected one 2D image per slice");
        if (spec.nchannels != 1)
            return fail(err, err_size,
                        where + ": has " + std::to_string(spec.nchannels) + " channels, expected 1 (grey float32)");
        if (count == 0) {
            width = spec.width;
            height = spec.height;
        } else if (spec.width != width || spec.height != height) {
            return fail(err, err_size,
                        where + ": size " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                            " differs from the first image's " + std::to_string(width) + "x" + std::to_string(height));
        }
        ++count;
    }
    (void)in->geterror();  // the failed seek past the last image is not an error
    if (count == 0) return fail(err, err_size, "cannot read " + path + ": no images in file");
    *count_out = count;
    *height_out = height;
    *width_out = width;
    return 1;
}

int gjp_image_codec_read(const char *path_c, float *dst, int64_t first, int64_t count, int64_t height, int64_t width,
                         char *err, size_t err_size) {
    const std::string path = path_c;
    auto in = OIIO::ImageInput::open(path);
    if (!in) return fail(err, err_size, "cannot read " + path + ": " + oiio_error(""));
    for (int64_t i = 0; i < count; ++i) {
        float *image = dst + static_cast<size_t>(i * height * width);
        const int page = static_cast<int>(first + i);
        if (!in->read_image(page, 0, 0, 1, OIIO::TypeDesc::FLOAT, image))
            return fail(err, err_size,
                        "cannot read " + path + " (image " + std::to_string(page) + "): " + oiio_error(in->geterror()));
    }
    in->close();
    return 1;
}

int gjp_image_codec_write(const char *path_c, gjp_image_codec_image image, void *context, int64_t n, int64_t h,
                          int64_t w, const char *page_name, char *err, size_t err_size) {
    const std::string path = path_c;
    auto out = OIIO::ImageOutput::create(path);
    if (!out) return fail(err, err_size, oiio_error(""));
    if (n > 1 && !out->supports("multiimage"))
        return fail(err, err_size, std::string("the ") + out->format_name() + " writer cannot store several images");
    OIIO::ImageSpec spec(static_cast<int>(w), static_cast<int>(h), 1, OIIO::TypeDesc::FLOAT);
    if (is_tiff(path)) spec.attribute("compression", "zip");
    std::vector<OIIO::ImageSpec> specs(static_cast<size_t>(n), spec);
    for (int64_t i = 0; i < n; ++i) specs[i].attribute("oiio:subimagename", page_name + std::to_string(i));
    if (!out->open(path, static_cast<int>(n), specs.data())) return fail(err, err_size, oiio_error(out->geterror()));
    for (int64_t i = 0; i < n; ++i) {
        if (i > 0 && !out->open(path, specs[i], OIIO::ImageOutput::AppendSubimage)) {
            out->close();
            return fail(err, err_size, oiio_error(out->geterror()));
        }
        if (!out->write_image(OIIO::TypeDesc::FLOAT, image(context, i))) {
            out->close();
            return fail(err, err_size, oiio_error(out->geterror()));
        }
    }
    if (!out->close()) return fail(err, err_size, oiio_error(out->geterror()));
    std::string why;
    if (!reads_back_as_written<float>(
            path, [&](int64_t i) { return image(context, i); }, n, h, w, OIIO::TypeDesc::FLOAT, why))
        return fail(err, err_size, why);
    return 1;
}

int gjp_image_codec_write_grey8(const char *path_c, const unsigned char *pixels, int64_t rows, int64_t cols, char *err,
                                size_t err_size) {
    const std::string path = path_c;
    auto out = OIIO::ImageOutput::create(path);
    if (!out) return fail(err, err_size, oiio_error(""));
    OIIO::ImageSpec spec(static_cast<int>(cols), static_cast<int>(rows), 1, OIIO::TypeDesc::UINT8);
    if (!out->open(path, spec)) return fail(err, err_size, oiio_error(out->geterror()));
    if (!out->write_image(OIIO::TypeDesc::UINT8, pixels)) {
        out->close();
        return fail(err, err_size, oiio_error(out->geterror()));
    }
    if (!out->close()) return fail(err, err_size, oiio_error(out->geterror()));
    std::string why;
    if (!reads_back_as_written<unsigned char>(
            path, [&](int64_t) { return pixels; }, 1, rows, cols, OIIO::TypeDesc::UINT8, why))
        return fail(err, err_size, why);
    return 1;
}

}  // extern "C"
