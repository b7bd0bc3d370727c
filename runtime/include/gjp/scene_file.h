#pragma once
// Scene files: a scene and what the user asks of it, as JSON
// (docs/scene-format.md, schema docs/scene.schema.json).
#include <string>
#include <vector>

#include "gjp/variant_kinds.h"
#include "scene.h"

namespace gjp {

struct SceneFile {
    Scene scene;                                            // validated (validate_scene)
    Model model = Model::gjp_lin;                           // gjp_lin or gjp_spl
    std::vector<Direction> directions{Direction::forward};  // forward and/or backward
    std::vector<std::string> targets{"host"};               // host and/or host-opencl
};

// Reads and validates a scene file. Geometry files it names are read relative
// to the scene file's directory. Throws Error naming the file, the JSON path
// (e.g. volume.shape[2]) and what is wrong.
SceneFile read_scene_file(const std::string &path);
// The same from JSON text; `source` names it in messages, `base_dir` resolves
// geometry files.
SceneFile parse_scene_json(const std::string &text, const std::string &source, const std::string &base_dir = ".");

}  // namespace gjp
