#include "ray_tracer.h"

#include <deep/error.h>

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace render {

struct RayTracer::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    std::vector<const ObjectGeometry*> byGeomId; // Embree geometry id -> our geometry
    std::vector<std::vector<std::uint32_t>> triangleToQuad;
    std::vector<std::vector<glm::vec3>> quadNormals; // per quad of a static mesh, else empty

    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
};

namespace {

void check(RTCDevice device, const char* what) {
    const RTCError e = rtcGetDeviceError(device);
    if (e != RTC_ERROR_NONE)
        throw deep::Error(std::string("Embree: ") + what + " failed (error " +
                          std::to_string(int(e)) + ")");
}

// The intersection context carries the hit list; the filter records each hit and rejects it so
// that Embree keeps traversing.
struct CollectContext {
    RTCIntersectContext base;
    const RayTracer* tracer;
    std::vector<SurfaceHit>* hits;
    std::size_t found;
    std::size_t cap;
};

} // namespace

// Filter callbacks need the geometry tables; kept as a friend-free free function via the Impl.
static void collectFilter(const RTCFilterFunctionNArguments* args) {
    auto* ctx = reinterpret_cast<CollectContext*>(const_cast<RTCIntersectContext*>(args->context));
    args->valid[0] = 0; // reject: continue traversal
    SurfaceHit h;
    h.t = RTCRayN_tfar(args->ray, args->N, 0);
    h.object =
        int(RTCHitN_geomID(args->hit, args->N, 0)); // geometry id for now; mapped by the caller
    h.primitive = RTCHitN_primID(args->hit, args->N, 0);
    h.normal = {RTCHitN_Ng_x(args->hit, args->N, 0), RTCHitN_Ng_y(args->hit, args->N, 0),
                RTCHitN_Ng_z(args->hit, args->N, 0)};
    for (const SurfaceHit& o : *ctx->hits) // an edge shared by two triangles reports twice
        if (o.object == h.object && std::abs(o.t - h.t) <= 1e-6f * std::max(1.0f, std::abs(h.t)))
            return;
    ++ctx->found;
    auto& hits = *ctx->hits;
    if (hits.size() < ctx->cap) {
        hits.push_back(h);
        return;
    }
    auto farthest =
        std::max_element(hits.begin(), hits.end(),
                         [](const SurfaceHit& a, const SurfaceHit& b) { return a.t < b.t; });
    if (farthest != hits.end() && h.t < farthest->t) *farthest = h;
}

RayTracer::RayTracer(const std::vector<ObjectGeometry>& geometry)
    : impl_(std::make_unique<Impl>()) {
    impl_->device = rtcNewDevice("verbose=0");
    if (!impl_->device) throw deep::Error("Embree: cannot create a device");
    impl_->scene = rtcNewScene(impl_->device);
    rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION | RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);

    for (const ObjectGeometry& g : geometry) {
        const unsigned steps = g.moving ? 2u : 1u;
        RTCGeometry geom = nullptr;
        std::vector<std::uint32_t> triToQuad;
        if (g.kind == ShapeKind::Sphere || g.kind == ShapeKind::Disk) {
            const bool disk = g.kind == ShapeKind::Disk;
            geom = rtcNewGeometry(impl_->device, disk ? RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT
                                                      : RTC_GEOMETRY_TYPE_SPHERE_POINT);
            rtcSetGeometryTimeStepCount(geom, steps);
            for (unsigned t = 0; t < steps; ++t) {
                auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX,
                                                                      t, RTC_FORMAT_FLOAT4, 16, 1));
                v[0] = g.centre[t].x, v[1] = g.centre[t].y, v[2] = g.centre[t].z,
                v[3] = g.radius[t];
                if (disk) {
                    auto* n = static_cast<float*>(rtcSetNewGeometryBuffer(
                        geom, RTC_BUFFER_TYPE_NORMAL, t, RTC_FORMAT_FLOAT3, 12, 1));
                    n[0] = g.normal[t].x, n[1] = g.normal[t].y, n[2] = g.normal[t].z;
                }
            }
        } else {
            geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
            rtcSetGeometryTimeStepCount(geom, steps);
            const std::size_t nv = g.mesh.positions[0].size();
            for (unsigned t = 0; t < steps; ++t) {
                auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
                    geom, RTC_BUFFER_TYPE_VERTEX, t, RTC_FORMAT_FLOAT3, 12, nv));
                for (std::size_t i = 0; i < nv; ++i) {
                    const glm::vec3& p = g.mesh.positions[t][i];
                    v[3 * i] = p.x, v[3 * i + 1] = p.y, v[3 * i + 2] = p.z;
                }
            }
            std::vector<glm::uvec3> tris;
            for (std::uint32_t q = 0; q < g.mesh.quads.size(); ++q) {
                const glm::uvec4& ix = g.mesh.quads[q];
                tris.push_back({ix[0], ix[1], ix[2]}), triToQuad.push_back(q);
                if (ix[3] != ix[2]) tris.push_back({ix[0], ix[2], ix[3]}), triToQuad.push_back(q);
            }
            auto* ib = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
                geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, tris.size()));
            for (std::size_t i = 0; i < tris.size(); ++i)
                ib[3 * i] = tris[i].x, ib[3 * i + 1] = tris[i].y, ib[3 * i + 2] = tris[i].z;
        }
        check(impl_->device, "building geometry");
        rtcCommitGeometry(geom);
        const unsigned id = rtcAttachGeometry(impl_->scene, geom);
        rtcReleaseGeometry(geom);
        if (impl_->byGeomId.size() <= id)
            impl_->byGeomId.resize(id + 1), impl_->triangleToQuad.resize(id + 1),
                impl_->quadNormals.resize(id + 1);
        impl_->byGeomId[id] = &g;
        impl_->triangleToQuad[id] = std::move(triToQuad);
        if (g.kind != ShapeKind::Sphere && g.kind != ShapeKind::Disk && !g.moving) {
            std::vector<glm::vec3>& normals = impl_->quadNormals[id];
            normals.resize(g.mesh.quads.size());
            for (std::uint32_t q = 0; q < normals.size(); ++q)
                normals[q] = quadNormal(g.mesh, q, 0.0f);
        }
    }
    rtcCommitScene(impl_->scene);
    check(impl_->device, "building the scene");
}

RayTracer::~RayTracer() = default;

bool RayTracer::boundingSphere(glm::vec3& centre, float& radius) const {
    // The union of the boxes at times 0 and 1 holds every time between.
    alignas(16) RTCLinearBounds b;
    rtcGetSceneLinearBounds(impl_->scene, &b);
    const glm::vec3 lo =
        glm::min(glm::vec3(b.bounds0.lower_x, b.bounds0.lower_y, b.bounds0.lower_z),
                 glm::vec3(b.bounds1.lower_x, b.bounds1.lower_y, b.bounds1.lower_z));
    const glm::vec3 hi =
        glm::max(glm::vec3(b.bounds0.upper_x, b.bounds0.upper_y, b.bounds0.upper_z),
                 glm::vec3(b.bounds1.upper_x, b.bounds1.upper_y, b.bounds1.upper_z));
    if (!(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z)) return false;
    const float r = 0.5f * glm::length(hi - lo);
    if (!std::isfinite(r)) return false;
    centre = 0.5f * (lo + hi);
    radius = r;
    return true;
}

namespace {

void setUpRay(RTCRay& r, const glm::vec3& o, const glm::vec3& d, float tNear, float tFar,
              float time01) {
    r.org_x = o.x, r.org_y = o.y, r.org_z = o.z;
    r.dir_x = d.x, r.dir_y = d.y, r.dir_z = d.z;
    r.tnear = tNear;
    r.tfar = tFar;
    r.time = time01;
    r.mask = ~0u;
    r.id = 0;
    r.flags = 0;
}

} // namespace

std::size_t RayTracer::allHits(const glm::vec3& origin, const glm::vec3& direction, float tNear,
                               float tFar, float time01, std::size_t maxHits,
                               std::vector<SurfaceHit>& hits) const {
    hits.clear();
    CollectContext ctx;
    rtcInitIntersectContext(&ctx.base);
    ctx.base.filter = collectFilter;
    ctx.tracer = this;
    ctx.hits = &hits;
    ctx.found = 0;
    ctx.cap = std::max<std::size_t>(1, maxHits);
    RTCRayHit rh;
    setUpRay(rh.ray, origin, direction, tNear, tFar, time01);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &ctx.base, &rh);
    for (SurfaceHit& h : hits) {
        const unsigned id = unsigned(h.object);
        const ObjectGeometry& g = *impl_->byGeomId[id];
        h.object = g.object;
        const float time = g.moving ? time01 : 0.0f;
        if (g.kind == ShapeKind::Sphere) {
            h.normal =
                glm::normalize(origin + direction * h.t - glm::mix(g.centre[0], g.centre[1], time));
        } else if (g.kind == ShapeKind::Disk) {
            h.normal = glm::normalize(glm::mix(g.normal[0], g.normal[1], time));
        } else {
            h.primitive = impl_->triangleToQuad[id][h.primitive];
            h.normal = g.moving ? quadNormal(g.mesh, h.primitive, time)
                                : impl_->quadNormals[id][h.primitive];
        }
    }
    std::sort(hits.begin(), hits.end(), [](const SurfaceHit& a, const SurfaceHit& b) {
        return a.t != b.t ? a.t < b.t : a.object < b.object;
    });
    return ctx.found;
}

bool RayTracer::nearestHit(const glm::vec3& origin, const glm::vec3& direction, float tNear,
                           float tFar, float time01, SurfaceHit& hit) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    setUpRay(rh.ray, origin, direction, tNear, tFar, time01);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    hit.t = rh.ray.tfar;
    hit.object = impl_->byGeomId[rh.hit.geomID]->object;
    hit.primitive = rh.hit.primID;
    hit.normal = glm::normalize(glm::vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
    return true;
}

} // namespace render
