#include "camera_model.h"

#include <cmath>

namespace render {

CameraModel::CameraModel(const Camera& camera) : camera_(camera) {
    const glm::dvec3 f = glm::normalize(camera.lookAt - camera.position);
    const glm::dvec3 r = glm::normalize(glm::cross(f, camera.up));
    const glm::dvec3 u = glm::cross(r, f);
    origin_ = glm::vec3(camera.position);
    forward_ = glm::vec3(f);
    right_ = glm::vec3(r);
    up_ = glm::vec3(u);
    const double tanHalf = std::tan(glm::radians(camera.horizontalFovDegrees) * 0.5);
    pixelsPerUnit_ = float(camera.width / (2.0 * tanHalf));
    centreX_ = float(camera.width * 0.5);
    centreY_ = float(camera.height * 0.5);
    lensRadius_ = float(camera.apertureRadius);
    invFocus_ = float(1.0 / camera.focusDepth);
}

Ray CameraModel::ray(float x, float y, float lensX, float lensY) const {
    const float sx = (x - centreX_) / pixelsPerUnit_;
    const float sy = (centreY_ - y) / pixelsPerUnit_;
    const glm::vec3 pinhole = forward_ + right_ * sx + up_ * sy;
    if (lensRadius_ == 0.0f) return {origin_, pinhole};
    // The ray from the lens point through the point of the focus plane the pinhole ray meets.
    const float lx = lensX * lensRadius_, ly = lensY * lensRadius_;
    const glm::vec3 lens = right_ * lx + up_ * ly;
    return {origin_ + lens, pinhole - lens * invFocus_};
}

float CameraModel::confusionRadiusPixels(float depth) const {
    if (lensRadius_ == 0.0f || depth <= 0.0f) return 0.0f;
    return lensRadius_ * std::abs(invFocus_ - 1.0f / depth) * pixelsPerUnit_;
}

} // namespace render
