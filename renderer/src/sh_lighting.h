// Environment light as order-2 real spherical harmonics (9 coefficients a colour channel) and the
// diffuse term from them (Ramamoorthi and Hanrahan 2001: the clamped cosine's zonal factors
// pi, 2pi/3, pi/4 per band). Directions are unit vectors in world space, +Y up; the basis is the
// usual real one in (x, y, z).
#pragma once

#include <glm/glm.hpp>

#include <array>
#include <functional>

namespace render {

using ShCoefficients = std::array<glm::vec3, 9>;

/// The nine basis functions at d: Y00, Y1-1 (y), Y10 (z), Y11 (x), Y2-2 (xy), Y2-1 (yz),
/// Y20 (3z^2 - 1), Y21 (xz), Y22 (x^2 - y^2).
std::array<float, 9> shBasis(const glm::vec3& d);

/// The projection of a constant radiance (only band 0: exact).
ShCoefficients shOfConstant(const glm::vec3& radiance);

/// The projection of radiance(d) by midpoint quadrature on a lat-long grid of width x height
/// cells (the mapping of LightSet::latLong; cell solid angles by sin(theta)).
ShCoefficients shOfLatLong(const std::function<glm::vec3(const glm::vec3&)>& radiance, int width,
                           int height);

/// (1/pi) * irradiance at normal n from the projected radiance: what a white Lambert surface
/// reflects (the quantity of LightSet::environmentDiffuse), clamped at 0.
glm::vec3 shDiffuse(const ShCoefficients& c, const glm::vec3& n);

} // namespace render
