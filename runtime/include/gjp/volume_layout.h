#pragma once
// The volume layouts a pipeline may ask for (VolumeLayout, common/gjp/variant_kinds.h), and
// the conversion at the boundary from the file layout (Volume, x fastest) to
// the pipeline's padded buffer. A pipeline names its layout through the name
// of its volume argument in its metadata, so loaded libraries need no extra
// description.
#include <HalideBuffer.h>

#include <string>

#include "arrays.h"
#include "gjp/variant_kinds.h"
#include "scene.h"

struct halide_filter_metadata_t;

namespace gjp {

// The layout a volume argument of this name wants; false when the name is no
// volume argument.
bool volume_layout_of_argument(const std::string &name, VolumeLayout *layout);

// The layout of the pipeline's volume argument. Throws Error when it has none.
VolumeLayout volume_layout_of(const halide_filter_metadata_t *metadata);

// The volume in the pipeline's layout, with the one-voxel zero border
// (coordinates -1 .. N along every axis) and extra_low_z more zero slices
// below z = -1 (the column-shared form's, common/gjp/column_shared_blocks.h),
// in the pipeline's axes `order` (scene.h), marked host-dirty.
Halide::Runtime::Buffer<float> pipeline_volume(const Volume &volume, VolumeLayout layout, int extra_low_z = 0,
                                               const AxisOrder &order = {});

}  // namespace gjp
