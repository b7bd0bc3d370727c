#include "gjp/mapped_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>

#include "file_commit.h"
#include "gjp/error.h"

namespace gjp {

namespace {

void require_little_endian(const std::string &path) {
    const uint32_t one = 1;
    unsigned char first;
    std::memcpy(&first, &one, 1);
    if (first != 1) throw Error(path + ": memory-mapped .raw files need a little-endian host");
}

size_t page_size() {
    return size_t(::sysconf(_SC_PAGESIZE));
}

// The whole pages inside bytes [begin, end) of a mapping at `base`.
void whole_pages(const void *base, size_t begin, size_t end, char *&first, size_t &length) {
    const size_t page = page_size();
    const size_t b = (begin + page - 1) / page * page, e = end / page * page;
    first = const_cast<char *>(static_cast<const char *>(base)) + b;
    length = e > b ? e - b : 0;
}

}  // namespace

bool is_raw_path(const std::string &path) {
    std::string ext = detail::extension_of(path);
    for (char &c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".raw";
}

MappedRawVolume::MappedRawVolume(const std::string &path, const std::array<int64_t, 3> &shape)
    : path_(path), shape_(shape) {
    require_little_endian(path);
    if (shape[0] <= 0 || shape[1] <= 0 || shape[2] <= 0)
        throw Error(path + ": a .raw volume needs its shape (Nx, Ny, Nz, all positive)");
    bytes_ = size_t(shape[0]) * size_t(shape[1]) * size_t(shape[2]) * sizeof(float);
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw Error("cannot read " + path + ": " + detail::os_error(errno));
    struct stat st;
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        throw Error("cannot read " + path + ": not a regular file");
    }
    if (size_t(st.st_size) != bytes_) {
        ::close(fd);
        throw Error(path + ": size " + std::to_string(st.st_size) + " bytes does not match shape " +
                    std::to_string(shape[0]) + "x" + std::to_string(shape[1]) + "x" + std::to_string(shape[2]) + " (" +
                    std::to_string(bytes_) + " bytes of float32)");
    }
    void *p = ::mmap(nullptr, bytes_, PROT_READ, MAP_SHARED, fd, 0);
    const int err = errno;
    ::close(fd);
    if (p == MAP_FAILED) throw Error("cannot map " + path + " into memory: " + detail::os_error(err));
    ::madvise(p, bytes_, MADV_SEQUENTIAL);
    data_ = static_cast<const float *>(p);
}

MappedRawVolume::~MappedRawVolume() {
    if (data_) ::munmap(const_cast<float *>(data_), bytes_);
}

void MappedRawVolume::release_planes(int64_t z0, int64_t nz) const {
    const size_t plane = size_t(shape_[0]) * size_t(shape_[1]) * sizeof(float);
    char *first;
    size_t length;
    whole_pages(data_, size_t(z0) * plane, std::min(bytes_, size_t(z0 + nz) * plane), first, length);
    if (length) ::madvise(first, length, MADV_DONTNEED);
}

MappedRawOutput::MappedRawOutput(const std::string &path, size_t floats) : path_(path), bytes_(floats * sizeof(float)) {
    require_little_endian(path);
    if (floats == 0) throw Error("cannot write " + path + ": empty output");
    tmp_ = std::make_unique<detail::UnfinishedFile>(path, detail::extension_of(path));
    const int fd = ::open(tmp_->path().c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw Error("cannot write " + path + ": " + detail::os_error(errno));
    // Every block now: a full disk shows here, not as SIGBUS mid-run.
    const int alloc = ::posix_fallocate(fd, 0, off_t(bytes_));
    if (alloc != 0) {
        ::close(fd);
        throw Error("cannot write " + path + ": reserving " + std::to_string(bytes_) + " bytes failed (" +
                    detail::os_error(alloc) + ")");
    }
    void *p = ::mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    const int err = errno;
    ::close(fd);
    if (p == MAP_FAILED) throw Error("cannot map " + path + " into memory: " + detail::os_error(err));
    data_ = static_cast<float *>(p);
}

void MappedRawOutput::flush(size_t begin, size_t n) {
    const size_t b = begin * sizeof(float), e = std::min(bytes_, (begin + n) * sizeof(float));
    const size_t page = page_size();
    char *start = reinterpret_cast<char *>(data_) + b / page * page;
    const size_t length = e - b / page * page;
    if (::msync(start, length, MS_SYNC) != 0) throw Error("cannot write " + path_ + ": " + detail::os_error(errno));
    char *first;
    size_t whole;
    whole_pages(data_, b, e, first, whole);
    if (whole) ::madvise(first, whole, MADV_DONTNEED);
}

void MappedRawOutput::unmap() {
    if (data_) ::munmap(data_, bytes_);
    data_ = nullptr;
}

void MappedRawOutput::commit() {
    if (::msync(data_, bytes_, MS_SYNC) != 0) {
        const int err = errno;
        unmap();
        throw Error("cannot write " + path_ + ": " + detail::os_error(err));
    }
    unmap();
    tmp_->commit();
}

MappedRawOutput::~MappedRawOutput() {
    unmap();  // before tmp_ removes the file it maps
}

}  // namespace gjp
