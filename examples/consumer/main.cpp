// Projects the Shepp-Logan phantom of its scene with the projector generated
// for that scene at build time (gjp_add_projector) and with gjp's built-in
// generic variant, and checks that they agree.
#include <cstdio>

#include "consumer_projector.h"  // generated: int consumer_projector(...), _argv, _metadata
#include "gjp/cross_validation.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/library_loader.h"
#include "gjp/phantom.h"
#include "gjp/scene_file.h"

int main() {
    try {
        const gjp::SceneFile sf = gjp::read_scene_file(CONSUMER_SCENE);
        const gjp::Variant own =
            gjp::linked_variant(consumer_projector_MANIFEST, consumer_projector_argv, consumer_projector_metadata);
        const gjp::Variant &built_in = gjp::find_variant({sf.model, sf.scene.beam});
        const gjp::Volume phantom = gjp::shepp_logan(sf.scene.volume);
        const gjp::Projections mine = gjp::forward(phantom, sf.scene, own);
        const gjp::Projections theirs = gjp::forward(phantom, sf.scene, built_in);
        const gjp::Agreement a = gjp::compare(theirs, mine, 1e-5);
        std::printf("%s (%s form, %s) vs built-in %s: %s\n", own.name.c_str(), gjp::to_string(own.form).c_str(),
                    own.target.c_str(), built_in.name.c_str(), a.summary().c_str());
        return a.pass ? 0 : 1;
    } catch (const gjp::Error &e) {
        std::fprintf(stderr, "consumer: %s\n", e.what());
        return 1;
    }
}
