#include "sim/boundary/boundary_model.h"

#include "sim/core/error.h"

namespace orilla {

std::unique_ptr<BoundaryModel> makeAkinci2012(const SceneDesc& scene, float soundSpeed);
std::unique_ptr<BoundaryModel> makePereaCordero(const SceneDesc& scene, float soundSpeed);
std::unique_ptr<BoundaryModel> makeOger2006(const SceneDesc& scene, float soundSpeed);
std::unique_ptr<BoundaryModel> makeBecker2009(const SceneDesc& scene, float soundSpeed);

std::unique_ptr<BoundaryModel> makeBoundaryModel(const SceneDesc& scene, float soundSpeed) {
    switch (scene.boundary.method) {
        case BoundaryMethod::Akinci2012: return makeAkinci2012(scene, soundSpeed);
        case BoundaryMethod::PereaCordero: return makePereaCordero(scene, soundSpeed);
        case BoundaryMethod::Oger2006: return makeOger2006(scene, soundSpeed);
        case BoundaryMethod::Becker2009: return makeBecker2009(scene, soundSpeed);
    }
    throw Error(scene.sourcePath + ": /boundary/method: unknown boundary model " +
                std::to_string(static_cast<int>(scene.boundary.method)));
}

}  // namespace orilla
