#pragma once
// Files written whole or not at all: a write goes to a temporary file beside
// its target and is renamed into place once complete (image_io.cpp,
// mapped_file.cpp), so an interrupted run never leaves a half-written result;
// the temporary file is registered for removal on signals
// (gjp/output_files.h, output_files.cpp).
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "gjp/error.h"

namespace gjp::detail {

inline std::string os_error(int err) {
    return std::strerror(err);
}

// Extension of the file name (".tif"), including the dot, as written; "" if none.
inline std::string extension_of(const std::string &path) {
    const size_t slash = path.find_last_of('/');
    const size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    if (dot == 0 || (slash != std::string::npos && dot == slash + 1)) return "";  // ".hidden"
    return path.substr(dot);
}

// "out.tif" -> "out.tmp-1234.tif": the real extension stays last so that
// OpenImageIO picks the format from it.
inline std::string temp_name(const std::string &path, const std::string &ext) {
    const std::string stem = path.substr(0, path.size() - extension_of(path).size());
    return stem + ".tmp-" + std::to_string(static_cast<long>(::getpid())) + ext;
}

// The target's directory must exist and be writable; named in the error.
inline void check_writable_dir(const std::string &path) {
    std::filesystem::path dir = std::filesystem::path(path).parent_path();
    if (dir.empty()) dir = ".";
    std::error_code ec;
    if (!std::filesystem::exists(dir, ec))
        throw Error("cannot write " + path + ": directory '" + dir.string() + "' does not exist");
    if (!std::filesystem::is_directory(dir, ec))
        throw Error("cannot write " + path + ": '" + dir.string() + "' is not a directory");
    if (::access(dir.c_str(), W_OK) != 0)
        throw Error("cannot write " + path + ": directory '" + dir.string() + "' is not writable (" + os_error(errno) +
                    ")");
}

inline void remove_quietly(const std::string &path) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
}

// Moves the finished temporary file onto the target, or removes it and throws.
inline void commit(const std::string &tmp, const std::string &path) {
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        remove_quietly(tmp);
        throw Error("cannot write " + path + ": renaming the temporary file " + tmp + " failed (" + os_error(err) +
                    ")");
    }
}

// The temporary file of one write to `target`, with `extension` last (the
// target's own, so that the image codecs pick the format from it): checks
// that the target's directory is writable, and removes the temporary file
// unless committed, on errors and on the signals of
// remove_unfinished_files_on_signals().
class UnfinishedFile {
public:
    UnfinishedFile(const std::string &target, const std::string &extension);
    ~UnfinishedFile();
    UnfinishedFile(const UnfinishedFile &) = delete;
    UnfinishedFile &operator=(const UnfinishedFile &) = delete;

    const std::string &path() const { return tmp_; }  // where to write
    void commit();                                    // renamed onto the target (Error, and no file, if that fails)

private:
    std::string target_, tmp_;
    int slot_ = -1;
    bool done_ = false;
};

}  // namespace gjp::detail
