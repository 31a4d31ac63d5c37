#include "scene_json.h"

#include <deep/error.h>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>

namespace render {
namespace {

using Json = nlohmann::json;

// A JSON value with its path from the root, for messages.
class Node {
public:
    Node(const Json& j, std::string path, const std::string& file)
        : j_(j), path_(std::move(path)), file_(file) {}

    const Json& json() const { return j_; }
    const std::string& path() const { return path_; }

    [[noreturn]] void fail(const std::string& what) const {
        throw deep::Error(file_ + ": " + (path_.empty() ? std::string("(top level)") : path_) +
                          ": " + what);
    }

    void requireObject(std::initializer_list<const char*> allowed) const {
        if (!j_.is_object()) fail("expected an object");
        for (auto it = j_.begin(); it != j_.end(); ++it) {
            bool known = false;
            for (const char* a : allowed) known = known || it.key() == a;
            if (!known) {
                std::string list;
                for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
                Node(it.value(), child(it.key()), file_)
                    .fail("unknown field (expected one of: " + list + ")");
            }
        }
    }

    bool has(const char* key) const { return j_.contains(key); }
    Node operator[](const char* key) const { return Node(j_.at(key), child(key), file_); }
    Node at(std::size_t i) const {
        return Node(j_.at(i), path_ + "[" + std::to_string(i) + "]", file_);
    }

    double number(double lo = -HUGE_VAL, double hi = HUGE_VAL) const {
        if (!j_.is_number()) fail("expected a number");
        const double v = j_.get<double>();
        if (!std::isfinite(v)) fail("expected a finite number");
        if (v < lo || v > hi) {
            std::ostringstream s;
            s << "value " << v << " out of range [" << lo << ", " << hi << "]";
            fail(s.str());
        }
        return v;
    }
    int integer(int lo, int hi) const {
        if (!j_.is_number_integer()) fail("expected an integer");
        const long long v = j_.get<long long>();
        if (v < lo || v > hi)
            fail("value " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " +
                 std::to_string(hi) + "]");
        return int(v);
    }
    bool boolean() const {
        if (!j_.is_boolean()) fail("expected true or false");
        return j_.get<bool>();
    }
    std::string string() const {
        if (!j_.is_string()) fail("expected a string");
        return j_.get<std::string>();
    }
    std::vector<double> numbers(std::size_t n, double lo = -HUGE_VAL, double hi = HUGE_VAL) const {
        if (!j_.is_array() || j_.size() != n)
            fail("expected an array of " + std::to_string(n) + " numbers");
        std::vector<double> v;
        for (std::size_t i = 0; i < n; ++i) v.push_back(at(i).number(lo, hi));
        return v;
    }
    glm::dvec3 vec3(double lo = -HUGE_VAL, double hi = HUGE_VAL) const {
        const auto v = numbers(3, lo, hi);
        return {v[0], v[1], v[2]};
    }
    /// A number s (meaning s, s, s) or an array of 3.
    glm::dvec3 scalarOrVec3(double lo, double hi) const {
        if (j_.is_number()) {
            const double s = number(lo, hi);
            return {s, s, s};
        }
        if (!j_.is_array() || j_.size() != 3) fail("expected a number or an array of 3 numbers");
        return vec3(lo, hi);
    }

private:
    std::string child(const std::string& key) const {
        return path_.empty() ? key : path_ + "." + key;
    }
    const Json& j_;
    std::string path_;
    const std::string& file_;
};

glm::dmat4 parseTransform(const Node& n) {
    n.requireObject({"translate", "rotate", "scale", "matrix"});
    if (n.has("matrix")) {
        if (n.has("translate") || n.has("rotate") || n.has("scale"))
            n["matrix"].fail("give either a matrix or translate/rotate/scale, not both");
        const auto m = n["matrix"].numbers(16);
        glm::dmat4 out;
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c)
                out[c][r] = m[std::size_t(r * 4 + c)]; // row-major in the file
        if (out[0][3] != 0 || out[1][3] != 0 || out[2][3] != 0 || out[3][3] != 1)
            n["matrix"].fail("expected an affine matrix (last row 0, 0, 0, 1)");
        if (std::abs(glm::determinant(glm::dmat3(out))) < 1e-12)
            n["matrix"].fail("matrix is singular");
        return out;
    }
    glm::dmat4 m(1.0);
    if (n.has("translate")) m = glm::translate(m, n["translate"].vec3());
    if (n.has("rotate")) { // degrees about X, then Y, then Z (applied to the object in that order)
        const glm::dvec3 r = glm::radians(n["rotate"].vec3(-1e6, 1e6));
        m = glm::rotate(m, r.z, glm::dvec3(0, 0, 1));
        m = glm::rotate(m, r.y, glm::dvec3(0, 1, 0));
        m = glm::rotate(m, r.x, glm::dvec3(1, 0, 0));
    }
    if (n.has("scale")) {
        const glm::dvec3 s = n["scale"].scalarOrVec3(-1e9, 1e9);
        if (std::abs(s.x * s.y * s.z) < 1e-12) n["scale"].fail("scale must not be zero");
        m = glm::scale(m, s);
    }
    return m;
}

Material parseMaterial(const Node& n) {
    n.requireObject({"color", "emission", "opacity", "metallic", "roughness", "specular",
                     "energy_compensation"});
    Material m;
    if (n.has("color")) m.color = n["color"].vec3(0, 1);
    if (n.has("emission")) m.emission = n["emission"].vec3(0, 1e9);
    if (n.has("opacity")) m.opacity = n["opacity"].number(0, 1);
    if (n.has("metallic")) m.metallic = n["metallic"].number(0, 1);
    if (n.has("roughness")) m.roughness = n["roughness"].number(0, 1);
    if (n.has("specular")) m.specular = n["specular"].number(0, 1);
    if (n.has("energy_compensation")) m.energyCompensation = n["energy_compensation"].boolean();
    return m;
}

std::string resolvePath(const Node& n, const std::filesystem::path& folder, const char* what) {
    std::filesystem::path p(n.string());
    if (p.is_relative()) p = folder / p;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(p, ec))
        n.fail(std::string(what) + " not found: " + p.string());
    return p.string();
}

glm::dvec3 unitVector(const Node& n) {
    const glm::dvec3 v = n.vec3();
    if (glm::length(v) < 1e-12) n.fail("direction must not be zero");
    return glm::normalize(v);
}

Light parseLight(const Node& n, const std::filesystem::path& folder) {
    n.requireObject({"type", "position", "direction", "look_at", "color", "intensity", "cone_angle",
                     "falloff", "texture", "shadows"});
    Light l;
    if (!n.has("type")) n.fail("a light needs \"type\" (point, spot or directional)");
    const std::string type = n["type"].string();
    if (type == "point")
        l.kind = LightKind::Point;
    else if (type == "spot")
        l.kind = LightKind::Spot;
    else if (type == "directional")
        l.kind = LightKind::Directional;
    else
        n["type"].fail("unknown light type \"" + type + "\" (expected point, spot or directional)");
    if (n.has("position")) l.position = n["position"].vec3();
    if (n.has("direction") && n.has("look_at"))
        n["look_at"].fail("give either direction or look_at, not both");
    if (n.has("direction")) l.direction = unitVector(n["direction"]);
    if (n.has("look_at")) {
        const glm::dvec3 d = n["look_at"].vec3() - l.position;
        if (glm::length(d) < 1e-12) n["look_at"].fail("look_at coincides with the position");
        l.direction = glm::normalize(d);
    }
    if (n.has("color")) l.color = n["color"].vec3(0, 1e9);
    if (n.has("intensity")) l.intensity = n["intensity"].number(0, 1e12);
    if (n.has("cone_angle")) l.coneAngleDegrees = n["cone_angle"].number(0.01, 89.9);
    if (n.has("falloff")) l.falloffDegrees = n["falloff"].number(0, 89.9);
    if (l.falloffDegrees > l.coneAngleDegrees) l.falloffDegrees = l.coneAngleDegrees;
    if (n.has("texture")) l.texture = resolvePath(n["texture"], folder, "texture");
    if (n.has("shadows")) l.shadows = n["shadows"].boolean();
    const bool spot = l.kind == LightKind::Spot;
    for (const char* f : {"cone_angle", "falloff", "texture"})
        if (n.has(f) && !spot) n[f].fail("only a spot light has " + std::string(f));
    if (l.kind == LightKind::Directional && n.has("position"))
        n["position"].fail("a directional light has no position");
    return l;
}

Environment parseEnvironment(const Node& n, const std::filesystem::path& folder) {
    n.requireObject({"color", "intensity", "file", "diffuse"});
    Environment e;
    if (n.has("color")) e.color = n["color"].vec3(0, 1e9);
    if (n.has("intensity")) e.intensity = n["intensity"].number(0, 1e12);
    if (n.has("file")) {
        e.file = resolvePath(n["file"], folder, "environment image");
        if (!n.has("color")) e.color = glm::dvec3(1);
    }
    if (n.has("diffuse")) {
        const std::string d = n["diffuse"].string();
        if (d != "map" && d != "sh") n["diffuse"].fail("expected \"map\" or \"sh\"");
        e.shDiffuse = d == "sh";
    }
    return e;
}

Camera parseCamera(const Node& n) {
    n.requireObject({"resolution", "fov", "focal_length", "filmback", "position", "look_at", "up",
                     "near", "far", "aperture", "shutter"});
    Camera c;
    if (n.has("resolution")) {
        const Node r = n["resolution"];
        if (!r.json().is_array() || r.json().size() != 2) r.fail("expected [width, height]");
        c.width = r.at(0).integer(1, 65536);
        c.height = r.at(1).integer(1, 65536);
    }
    if (n.has("fov") && n.has("focal_length"))
        n["fov"].fail("give either fov or focal_length, not both");
    if (n.has("fov")) c.horizontalFovDegrees = n["fov"].number(0.01, 179);
    if (n.has("focal_length")) {
        c.focalLengthMm = n["focal_length"].number(0.1, 1e5);
        double filmWidth = 36.0; // full-frame 35 mm horizontal aperture
        if (n.has("filmback")) filmWidth = n["filmback"].numbers(2, 0.1, 1e4)[0];
        c.horizontalFovDegrees = glm::degrees(2.0 * std::atan(filmWidth / (2.0 * c.focalLengthMm)));
    } else if (n.has("filmback")) {
        n["filmback"].fail("filmback needs focal_length");
    }
    if (n.has("position")) c.position = n["position"].vec3();
    if (n.has("look_at")) c.lookAt = n["look_at"].vec3();
    if (n.has("up")) c.up = n["up"].vec3();
    const glm::dvec3 forward = c.lookAt - c.position;
    if (glm::length(forward) < 1e-12) n.fail("position and look_at coincide");
    if (glm::length(glm::cross(forward, c.up)) < 1e-9 * glm::length(forward) * glm::length(c.up))
        n.fail("up is parallel to the view direction");
    if (n.has("near")) c.nearDepth = n["near"].number(0, 1e30);
    if (n.has("far")) c.farDepth = n["far"].number(0, 1e30);
    if (c.farDepth <= c.nearDepth) n.fail("far must be greater than near");
    c.focusDepth = glm::length(forward);
    if (n.has("aperture")) {
        const Node a = n["aperture"];
        a.requireObject({"fstop", "radius", "focus_distance"});
        if (a.has("fstop") == a.has("radius")) a.fail("give exactly one of fstop or radius");
        if (a.has("focus_distance")) c.focusDepth = a["focus_distance"].number(1e-6, 1e30);
        if (a.has("radius")) c.apertureRadius = a["radius"].number(0, 1e9);
        if (a.has("fstop")) {
            if (c.focalLengthMm <= 0)
                a["fstop"].fail("fstop needs the camera's focal_length (or give radius)");
            // Scene units are metres: aperture diameter = focal length / f-number.
            c.apertureRadius = c.focalLengthMm * 1e-3 / (2.0 * a["fstop"].number(0.1, 1e4));
        }
    }
    if (n.has("shutter")) {
        const auto s = n["shutter"].numbers(2, 0, 1);
        if (s[1] < s[0]) n["shutter"].fail("shutter close must not be before open");
        c.shutterOpen = s[0];
        c.shutterClose = s[1];
    }
    return c;
}

Shape parseShape(const Node& n, const std::string& type, const std::filesystem::path& folder) {
    Shape s;
    if (type == "sphere") {
        s.kind = ShapeKind::Sphere;
        if (n.has("radius")) s.radius = n["radius"].number(1e-9, 1e9);
    } else if (type == "disk") {
        s.kind = ShapeKind::Disk;
        if (n.has("radius")) s.radius = n["radius"].number(1e-9, 1e9);
    } else if (type == "box") {
        s.kind = ShapeKind::Box;
        if (n.has("size")) s.size = n["size"].scalarOrVec3(1e-9, 1e9);
    } else if (type == "quad") {
        s.kind = ShapeKind::Quad;
        if (n.has("size")) {
            const auto v = n["size"].numbers(2, 1e-9, 1e9);
            s.size = {v[0], v[1], 0};
        }
    } else if (type == "mesh") {
        s.kind = ShapeKind::Mesh;
        if (!n.has("file")) n.fail("a mesh needs \"file\" (an OBJ path)");
        std::filesystem::path p(n["file"].string());
        if (p.is_relative()) p = folder / p;
        std::error_code ec;
        if (!std::filesystem::is_regular_file(p, ec))
            n["file"].fail("mesh file not found: " + p.string());
        s.file = p.string();
    } else {
        n["type"].fail("unknown type \"" + type + "\" (expected sphere, box, quad, disk or mesh)");
    }
    const bool hasRadius = s.kind == ShapeKind::Sphere || s.kind == ShapeKind::Disk;
    const bool hasSize = s.kind == ShapeKind::Box || s.kind == ShapeKind::Quad;
    if (n.has("radius") && !hasRadius) n["radius"].fail("a " + type + " has no radius");
    if (n.has("size") && !hasSize) n["size"].fail("a " + type + " has no size");
    if (n.has("file") && s.kind != ShapeKind::Mesh) n["file"].fail("only a mesh has a file");
    return s;
}

} // namespace

Scene parseScene(const std::string& text, const std::string& path) {
    Json root;
    try {
        root = Json::parse(text);
    } catch (const Json::parse_error& e) {
        // nlohmann's message ends with the byte position; keep it, drop its "[json.exception...]"
        // prefix
        std::string what = e.what();
        const auto close = what.find("] ");
        if (close != std::string::npos) what = what.substr(close + 2);
        throw deep::Error(path + ": not valid JSON: " + what);
    }
    Scene scene;
    scene.path = path;
    const Node top(root, "", path);
    top.requireObject({"camera", "materials", "objects", "lights", "environment",
                       "ambient_occlusion", "indirect", "media"});
    if (top.has("camera")) scene.camera = parseCamera(top["camera"]);
    const std::filesystem::path sceneFolder = std::filesystem::path(path).parent_path();
    if (top.has("lights")) {
        const Node ls = top["lights"];
        if (!ls.json().is_array()) ls.fail("expected an array");
        for (std::size_t i = 0; i < ls.json().size(); ++i)
            scene.lights.push_back(parseLight(ls.at(i), sceneFolder));
    }
    if (top.has("media")) {
        const Node ms = top["media"];
        if (!ms.json().is_array()) ms.fail("expected an array");
        for (std::size_t i = 0; i < ms.json().size(); ++i) {
            const Node m = ms.at(i);
            m.requireObject({"name", "type", "size", "radius", "transform", "scattering",
                             "absorption", "g", "id"});
            Medium md;
            md.name = m.has("name") ? m["name"].string() : "medium" + std::to_string(i);
            const std::string type = m.has("type") ? m["type"].string() : "box";
            if (type == "box")
                md.shape = ShapeKind::Box;
            else if (type == "sphere")
                md.shape = ShapeKind::Sphere;
            else
                m["type"].fail("unknown medium type \"" + type + "\" (expected box or sphere)");
            if (m.has("size")) {
                if (md.shape != ShapeKind::Box) m["size"].fail("a sphere medium has no size");
                md.size = m["size"].scalarOrVec3(1e-9, 1e9);
            }
            if (m.has("radius")) {
                if (md.shape != ShapeKind::Sphere) m["radius"].fail("a box medium has no radius");
                md.radius = m["radius"].number(1e-9, 1e9);
            }
            if (m.has("transform")) md.transform = parseTransform(m["transform"]);
            if (m.has("scattering")) md.scattering = m["scattering"].scalarOrVec3(0, 1e6);
            if (m.has("absorption")) md.absorption = m["absorption"].scalarOrVec3(0, 1e6);
            if (m.has("g")) md.g = m["g"].number(-0.99, 0.99);
            md.id = m.has("id") ? std::uint32_t(m["id"].integer(0, 2147483647))
                                : std::uint32_t(1000 + i);
            scene.media.push_back(md);
        }
    }
    if (top.has("environment"))
        scene.environment = parseEnvironment(top["environment"], sceneFolder);
    if (top.has("indirect")) {
        const Node ind = top["indirect"];
        ind.requireObject({"enabled", "vpls", "bounces", "clamp"});
        IndirectLight& il = scene.indirect;
        il.enabled = ind.has("enabled") ? ind["enabled"].boolean() : true;
        if (ind.has("vpls")) il.vplPaths = int(ind["vpls"].integer(1, 1 << 20));
        if (ind.has("bounces")) il.bounces = int(ind["bounces"].integer(1, 16));
        if (ind.has("clamp")) il.clampDistance = ind["clamp"].number(0, 1e12);
    }
    if (top.has("ambient_occlusion")) {
        const Node ao = top["ambient_occlusion"];
        ao.requireObject({"radius", "enabled"});
        scene.ambientOcclusion.enabled = ao.has("enabled") ? ao["enabled"].boolean() : true;
        if (ao.has("radius")) scene.ambientOcclusion.radius = ao["radius"].number(1e-9, 1e12);
    }

    std::vector<std::pair<std::string, Material>> named;
    if (top.has("materials")) {
        const Node ms = top["materials"];
        if (!ms.json().is_object()) ms.fail("expected an object of named materials");
        for (auto it = ms.json().begin(); it != ms.json().end(); ++it)
            named.emplace_back(it.key(), parseMaterial(ms[it.key().c_str()]));
    }

    if (!top.has("objects")) top.fail("a scene needs \"objects\"");
    const Node objs = top["objects"];
    if (!objs.json().is_array()) objs.fail("expected an array");
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    for (std::size_t i = 0; i < objs.json().size(); ++i) {
        const Node o = objs.at(i);
        o.requireObject({"name", "type", "radius", "size", "file", "transform", "motion",
                         "material", "id", "matte"});
        if (!o.has("type")) o.fail("an object needs \"type\"");
        Object obj;
        obj.name = o.has("name") ? o["name"].string() : "object" + std::to_string(i);
        obj.shape = parseShape(o, o["type"].string(), folder);
        if (o.has("transform")) obj.openTransform = parseTransform(o["transform"]);
        obj.closeTransform = obj.openTransform;
        if (o.has("motion")) {
            obj.closeTransform = parseTransform(o["motion"]);
            obj.moving = obj.closeTransform != obj.openTransform;
        }
        if (o.has("material")) {
            const Node m = o["material"];
            if (m.json().is_string()) {
                const std::string name = m.string();
                bool found = false;
                for (const auto& [k, v] : named)
                    if (k == name) obj.material = v, found = true;
                if (!found) m.fail("no material named \"" + name + "\" in \"materials\"");
            } else {
                obj.material = parseMaterial(m);
            }
        }
        obj.id = o.has("id") ? std::uint32_t(o["id"].integer(0, 2147483647)) : std::uint32_t(i + 1);
        if (o.has("matte")) obj.matte = o["matte"].boolean();
        scene.objects.push_back(std::move(obj));
    }
    return scene;
}

Scene loadScene(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw deep::Error(path + ": cannot open the scene file");
    in.seekg(0, std::ios::end);
    const auto size = in.tellg();
    if (size < 0 || size > (std::streamoff(64) << 20))
        throw deep::Error(path + ": scene file is not readable or larger than 64 MiB");
    in.seekg(0);
    std::string text(std::size_t(size), '\0');
    if (!in.read(text.data(), size)) throw deep::Error(path + ": cannot read the scene file");
    return parseScene(text, path);
}

} // namespace render
