#include "gjp/volume_output.h"

#include "gjp/error.h"
#include "gjp/image_io.h"
#include "gjp/mapped_file.h"

namespace gjp {

SlabbedVolumeOutput::SlabbedVolumeOutput(const std::string &path, const std::array<int64_t, 3> &shape)
    : path_(path), shape_(shape), scratch_(!is_raw_path(path)) {
    const size_t voxels = size_t(shape[0] * shape[1] * shape[2]);
    if (!scratch_) {
        map_ = std::make_unique<MappedRawOutput>(path, voxels);
        return;
    }
    // (Its own name, so that its temporary file and the image file's differ.)
    try {
        map_ = std::make_unique<MappedRawOutput>(path + ".planes.raw", voxels);
    } catch (const Error &e) {
        throw Error("cannot write " + path +
                    ": its scratch file (a .tif or .exr past memory is made in a .raw "
                    "beside it first, then written plane by plane): " +
                    e.what());
    }
}

SlabbedVolumeOutput::~SlabbedVolumeOutput() = default;

float *SlabbedVolumeOutput::data() {
    return map_->data();
}

void SlabbedVolumeOutput::flush(size_t begin, size_t n) {
    map_->flush(begin, n);
}

void SlabbedVolumeOutput::commit() {
    if (!scratch_) return map_->commit();
    const size_t plane = size_t(shape_[0] * shape_[1]);
    int64_t resident = -1;  // the plane whose pages the writer holds
    write_volume_planes(path_, shape_, [&](int64_t z) {
        if (resident >= 0 && resident != z) map_->flush(size_t(resident) * plane, plane);
        resident = z;
        return map_->data() + size_t(z) * plane;
    });
    map_.reset();  // never committed: the scratch file goes
}

}  // namespace gjp
