#pragma once
// What a scene needs of its projector, as a VariantRequest (gjp compile, and
// the specialisation benchmark).
#include <string>

#include "gjp/scene_file.h"
#include "variant_compiler.h"

namespace gjp {

// "<beam>/<form>", the key of schedules/tuned.json: form is column_shared where
// analyse_scene allows it, else generic.
std::string scene_class(const Scene &scene);

// The tuned schedules file of this build (or of the installation).
std::string default_tuning_file();

// The request for the scene's specialised projector on `target` (host or
// host-opencl): beam, model, driving axes, form, large_buffers, the tuned
// schedule (when `tuning_file` has one for the scene's class, target and
// model). function_name empty: gjp_<scene>_<backend>.
VariantRequest scene_variant_request(const SceneFile &scene_file, const std::string &target,
                                     const std::string &tuning_file, const std::string &function_name = "");

// The request for the scene's matched backprojector on `target`: the exact
// transpose of the generic forward model (gjp_backward), for the scene's beam
// kind and indexing limits. function_name empty: gjp_<scene>_<backend>_backward.
VariantRequest scene_backprojector_request(const SceneFile &scene_file, const std::string &target,
                                           const std::string &function_name = "");

// FNV-1a of the scene's geometry rows, shapes and spacing: which scene a
// library was compiled from.
std::string scene_hash(const Scene &scene);

}  // namespace gjp
