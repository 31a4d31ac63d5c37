// The scene a render sees: a camera and objects, in world units, after parsing (scene_json.h)
// and before any geometry is built. Everything has a default, so a scene names only what it uses.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace render {

struct Camera {
    int width = 640, height = 360; ///< resolution in pixels (square pixels)
    glm::dvec3 position{0, 0, 5};
    glm::dvec3 lookAt{0, 0, 0};
    glm::dvec3 up{0, 1, 0};
    double horizontalFovDegrees = 40; ///< from "fov" or from focal_length and filmback
    double focalLengthMm = 0;         ///< 0 when the scene gave a field of view
    double nearDepth = 1e-3;          ///< depth along the view axis, scene units
    double farDepth = 1e30;
    double apertureRadius = 0;                  ///< thin lens, scene units; 0 = pinhole
    double focusDepth = 5;                      ///< depth of the plane in focus
    double shutterOpen = 0, shutterClose = 0.5; ///< frame times: 0 = "transform", 1 = "motion"
    bool motionBlur() const { return shutterClose > shutterOpen; }
};

/// Metallic/roughness material (brdf.h). Without lights in the scene only colour, emission and
/// opacity matter (the headlight model of shading.h).
struct Material {
    glm::dvec3 color{0.8, 0.8, 0.8}; ///< base colour: diffuse albedo, or F0 for metals
    glm::dvec3 emission{0, 0, 0};    ///< emitted radiance
    double opacity = 1.0;            ///< alpha of every hit on the surface, in [0, 1]
    double metallic = 0.0;
    double roughness = 0.5;         ///< perceptual (alpha = roughness^2)
    double specular = 0.04;         ///< F0 of the dielectric part
    bool energyCompensation = true; ///< multiple-scattering compensation of the specular lobe
};

enum class LightKind { Point, Spot, Directional };

struct Light {
    LightKind kind = LightKind::Point;
    glm::dvec3 position{0, 5, 5};
    glm::dvec3 direction{0, -1, 0}; ///< spot axis or directional light's travel direction (unit)
    glm::dvec3 color{1, 1, 1};
    double intensity = 1.0;       ///< point/spot: radiant intensity (W/sr); directional: irradiance
    double coneAngleDegrees = 30; ///< spot: half-angle from the axis to the edge of the cone
    double falloffDegrees = 5;    ///< spot: width of the soft edge inside the cone
    std::string texture;          ///< spot: image projected through the cone (OpenImageIO)
    bool shadows = true;
};

/// Light from every direction: a constant radiance or a lat-long (equirectangular) image.
struct Environment {
    glm::dvec3 color{0, 0, 0};
    double intensity = 1.0;
    std::string file; ///< lat-long image, +Y up (docs/renderer.md gives the mapping)
    /// Diffuse term from the environment's order-2 spherical-harmonic projection (sh_lighting.h)
    /// instead of the cosine-convolved map ("diffuse": "sh").
    bool shDiffuse = false;
    bool enabled() const { return !file.empty() || color != glm::dvec3(0); }
};

/// Ambient occlusion settings of the scene (the method and quality knobs are render options).
struct AmbientOcclusion {
    bool enabled = false;
    double radius = 1.0; ///< occluders farther than this do not count (scene units)
};

/// One-bounce (or more) diffuse light between surfaces by instant radiosity (vpl.h): "indirect".
struct IndirectLight {
    bool enabled = false;
    int vplPaths = 256;         ///< paths traced from each point or spot light
    int bounces = 1;            ///< virtual point lights left along a path
    double clampDistance = 0.1; ///< VPL distances below this count as this (scene units)
};

enum class ShapeKind { Sphere, Box, Quad, Disk, Mesh };

/// A built-in shape in object space, or a mesh file. Quad and disk lie in the XY plane facing +Z,
/// box and quad are centred on the origin.
struct Shape {
    ShapeKind kind = ShapeKind::Sphere;
    double radius = 1;        ///< sphere, disk
    glm::dvec3 size{1, 1, 1}; ///< box (x, y, z), quad (x, y)
    std::string file;         ///< mesh: OBJ path, resolved against the scene's folder
};

struct Object {
    std::string name;
    Shape shape;
    glm::dmat4 openTransform{1.0};  ///< object to world at frame time 0
    glm::dmat4 closeTransform{1.0}; ///< at frame time 1 (== open unless "motion" is given)
    bool moving = false;
    Material material;
    std::uint32_t id = 0; ///< written to the id channel; defaults to index + 1
    bool matte = false;   ///< holdout: cuts out what is behind, emits nothing
};

/// A homogeneous participating medium filling a box or a sphere (single scattering, volume.h).
struct Medium {
    std::string name;
    ShapeKind shape = ShapeKind::Box;     ///< Box or Sphere
    glm::dvec3 size{1, 1, 1};             ///< box
    double radius = 1;                    ///< sphere
    glm::dmat4 transform{1.0};            ///< object to world (static)
    glm::dvec3 scattering{0.1, 0.1, 0.1}; ///< sigma_s per scene unit, per channel
    glm::dvec3 absorption{0, 0, 0};       ///< sigma_a per scene unit
    double g = 0;                         ///< Henyey-Greenstein asymmetry in (-1, 1)
    std::uint32_t id = 0;
};

struct Scene {
    std::string path; ///< the scene file, for messages
    Camera camera;
    std::vector<Object> objects;
    std::vector<Light> lights;
    Environment environment;
    AmbientOcclusion ambientOcclusion;
    IndirectLight indirect;
    std::vector<Medium> media;
    /// Without lights or an environment the renderer lights the scene with a headlight.
    bool lit() const { return !lights.empty() || environment.enabled(); }
};

} // namespace render
