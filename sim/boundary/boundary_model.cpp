#include "sim/boundary/boundary_model.h"

#include "sim/core/error.h"

namespace orilla {

std::unique_ptr<BoundaryModel> makeAkinci2012(const SceneDesc& scene, const DerivedParams& derived);
std::unique_ptr<BoundaryModel> makePereaCordero(const SceneDesc& scene, const DerivedParams& derived);
std::unique_ptr<BoundaryModel> makeOger2006(const SceneDesc& scene, const DerivedParams& derived);
std::unique_ptr<BoundaryModel> makeBecker2009(const SceneDesc& scene, const DerivedParams& derived);

bool wallsAreContainerBoxes(const SceneDesc& scene) {
    for (const BoundaryDesc& b : scene.boundaries)
        if (b.type != BoundaryShape::Box || b.orientation != Orientation::Inside) return false;
    return true;
}

bool wallsAreBoxes(const SceneDesc& scene) {
    for (const BoundaryDesc& b : scene.boundaries)
        if (b.type != BoundaryShape::Box) return false;
    return true;
}

std::unique_ptr<BoundaryModel> makeBoundaryModel(const SceneDesc& scene, const DerivedParams& derived) {
    switch (scene.boundary.method) {
        case BoundaryMethod::Akinci2012: return makeAkinci2012(scene, derived);
        case BoundaryMethod::PereaCordero: return makePereaCordero(scene, derived);
        case BoundaryMethod::Oger2006: return makeOger2006(scene, derived);
        case BoundaryMethod::Becker2009: return makeBecker2009(scene, derived);
    }
    throw Error(scene.sourcePath + ": /boundary/method: unknown boundary model " +
                std::to_string(static_cast<int>(scene.boundary.method)));
}

}  // namespace orilla
