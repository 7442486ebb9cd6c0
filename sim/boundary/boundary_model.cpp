#include "sim/boundary/boundary_model.h"

#include "sim/core/error.h"

namespace orilla {

std::unique_ptr<BoundaryModel> makeAkinci2012(const SceneDesc& scene, float soundSpeed);
std::unique_ptr<BoundaryModel> makePereaCordero(const SceneDesc& scene, float soundSpeed);
std::unique_ptr<BoundaryModel> makeOger2006(const SceneDesc& scene, float soundSpeed);
std::unique_ptr<BoundaryModel> makeBecker2009(const SceneDesc& scene, float soundSpeed);

std::unique_ptr<BoundaryModel> makeBoundaryModel(const SceneDesc& scene, float soundSpeed) {
    const std::string& m = scene.boundary.method;
    if (m == "akinci2012") return makeAkinci2012(scene, soundSpeed);
    if (m == "perea_cordero") return makePereaCordero(scene, soundSpeed);
    if (m == "oger2006") return makeOger2006(scene, soundSpeed);
    if (m == "becker2009") return makeBecker2009(scene, soundSpeed);
    throw Error(scene.sourcePath + ": /boundary/method: unknown boundary model '" + m + "'");
}

}  // namespace orilla
