#pragma once
// Variants compiled outside this library (gjp compile, gjp tune, a consumer's
// gjp_add_projector): a directory with a shared library and manifest.json.
// A loaded variant runs through ForwardProjector / forward() exactly like a
// built-in one; check_variant_fits refuses scenes it was not compiled for.
#include <string>

#include "registry.h"

namespace gjp {

constexpr int kManifestVersion = 1;

// dlopen()s the shared library named by DIR/manifest.json, looks up
// <fn>_argv and <fn>_metadata, checks the metadata's arguments (names, kinds,
// types, dimensions) against what the runtime passes, and returns the
// variant. Loaded once per directory and kept for the process lifetime.
// Throws Error for a missing or corrupt manifest, a library that does not
// load, missing symbols, mismatched arguments.
const Variant &load_library(const std::string &dir);

// The same description and checks for a pipeline linked into the program
// (its static library): the manifest written beside it, and its two entry points.
Variant linked_variant(const std::string &manifest_path, int (*argv)(void **),
                       const halide_filter_metadata_t *(*metadata)());

}  // namespace gjp
