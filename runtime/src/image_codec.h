#pragma once
// The image codec: TIFF, EXR and PNG through OpenImageIO, in a module of its
// own (libgjp_image_codec.so, image_codec_oiio.cpp) that image_io.cpp opens on
// the first image file. OpenImageIO pulls in about 250 shared libraries
// (OpenCV, FFmpeg, ...), whose loading and relocation took 0.8 s of every gjp
// call, raw files included; loaded on demand, a call on raw files pays none
// of it. A plain C interface, so that nothing C++ (exceptions, std types)
// crosses the module boundary.
#include <cstddef>
#include <cstdint>

extern "C" {

// Bumped whenever a signature below changes; a module of another version is refused.
constexpr int gjp_image_codec_abi = 3;
int gjp_image_codec_abi_version();

// Each returns 1 on success, or 0 with a NUL-terminated message (naming the
// file) in err[0 .. err_size).

// The number of images (pages) in the file and their common size; fails on
// deep, 3D or multi-channel images and on images of different sizes.
int gjp_image_codec_probe(const char *path, int64_t *count, int64_t *height, int64_t *width, char *err,
                          size_t err_size);
// Images first .. first + count - 1 as float32 into dst (count x height x
// width, width fastest).
int gjp_image_codec_read(const char *path, float *dst, int64_t first, int64_t count, int64_t height, int64_t width,
                         char *err, size_t err_size);
// Image i of a stack being written (h x w float32, width fastest). The
// writer asks for each image in order, twice (to write it, then to check
// what was written): a caller may let image i go once image i + 1 is asked
// for, so a stack larger than memory can come from a memory-mapped file.
typedef const float *(*gjp_image_codec_image)(void *context, int64_t i);
// Writes n float32 images (n x h x w) to path, one page each, named
// page_name0, page_name1, ...; zip compression where the format has it.
int gjp_image_codec_write(const char *path, gjp_image_codec_image image, void *context, int64_t n, int64_t h, int64_t w,
                          const char *page_name, char *err, size_t err_size);
// Writes one 8-bit grey image (rows x cols).
int gjp_image_codec_write_grey8(const char *path, const unsigned char *pixels, int64_t rows, int64_t cols, char *err,
                                size_t err_size);
}
