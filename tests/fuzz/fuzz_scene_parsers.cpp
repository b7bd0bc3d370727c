// libFuzzer target over the runtime's scene parsers and checks:
// parse_geometry_text, is_scene_name / named_scene, parse_beam_kind,
// validate_scene on a scene built from the parsed rows, and
// pipeline_geometry on the scenes that validate. No crash, no hang, no
// sanitizer report; every rejection must be a gjp::Error (anything else
// escapes and libFuzzer reports it as a crash).
//
// Input layout: the first kHeader bytes (when present) choose the scene's
// beam, volume shape, spacing, offset and detector shape (including zero,
// negative and huge values, to reach validate_scene's rejections); the rest
// is geometry text. The whole input is also tried as a scene name and as a
// geometry type.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "gjp/error.h"
#include "gjp/scene.h"

namespace {

constexpr size_t kHeader = 16;

double spacing_of(uint8_t b) {
    // 0, negative, tiny, ordinary and huge spacings
    if (b == 255) return std::nan("");
    if (b == 254) return INFINITY;
    if (b >= 240) return std::ldexp(1.0, int(b) - 240 - 60);  // 2^-60 .. 2^-47
    return (double(b) - 16.0) / 8.0;
}

void check_scene(const gjp::Scene &scene) {
    try {
        gjp::validate_scene(scene);
    } catch (const gjp::Error &) {
        return;
    }
    const std::vector<float> g = gjp::pipeline_geometry(scene);
    if (g.size() != scene.views.size() * size_t(gjp::pipeline_geometry_row_size())) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const std::string all(reinterpret_cast<const char *>(data), size);

    // Scene names: is_scene_name must agree with named_scene.
    const bool named = gjp::is_scene_name(all);
    try {
        const gjp::Scene s = gjp::named_scene(all);
        if (!named) __builtin_trap();  // named_scene accepted a name is_scene_name rejects
        if (s.volume.shape[0] <= 512) check_scene(s);
    } catch (const gjp::Error &) {
    }

    try {
        (void)gjp::parse_beam_kind(all);
    } catch (const gjp::Error &) {
    }

    // Header + geometry text.
    gjp::Scene scene;
    scene.name = "fuzz";
    std::string text = all;
    if (size >= kHeader) {
        const uint8_t *h = data;
        scene.beam = (h[0] & 1) ? gjp::BeamKind::parallel : gjp::BeamKind::cone;
        for (int k = 0; k < 3; k++) {
            scene.volume.shape[size_t(k)] = int64_t(h[1 + k]) - 8;
            scene.volume.spacing[size_t(k)] = spacing_of(h[4 + k]);
            scene.volume.offset[size_t(k)] = double(int8_t(h[7 + k])) * std::pow(10.0, double(h[10] % 8));
        }
        scene.detector.rows = int64_t(h[11]) - 4 + (h[13] == 255 ? (int64_t(1) << 40) : 0);
        scene.detector.cols = int64_t(h[12]) - 4;
        text = all.substr(kHeader);
    } else {
        scene.volume.shape = {8, 8, 8};
        scene.detector = {4, 4};
    }
    try {
        scene.views = gjp::parse_geometry_text(text, "fuzz input");
    } catch (const gjp::Error &) {
        return 0;
    }
    check_scene(scene);
    return 0;
}
