// The thin-lens camera of defocus(): lens radius, raster scale, circle of confusion, and the
// camera values a file's header may carry.
#include <deep/defocus.h>
#include <deep/error.h>

#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>

#include <cmath>
#include <string>

namespace deep {

double DefocusCamera::lensRadius() const {
    return focalLengthMm * 1e-3 / (2.0 * fStop) / sceneUnitMetres;
}

double DefocusCamera::pixelsPerUnit() const {
    // W / (2 tan(hfov / 2)) with tan(hfov / 2) = filmback / (2 focal length).
    return double(imageWidthPx) * focalLengthMm / filmbackWidthMm;
}

double DefocusCamera::cocScalePixels(double depth) const {
    if (!(depth > 0.0)) return 0.0; // NaN too; +inf is the CoC at infinity
    return lensRadius() * (1.0 / focusDistance - 1.0 / depth) * pixelsPerUnit();
}

double DefocusCamera::cocRadiusPixels(double depth) const {
    return std::abs(cocScalePixels(depth));
}

void DefocusCamera::validate() const {
    auto positive = [](double v, const char* what) {
        if (!(v > 0.0) || !std::isfinite(v))
            throw Error(std::string("defocus: ") + what + " must be a positive number, got " +
                        std::to_string(v));
    };
    positive(focalLengthMm, "focal length (mm)");
    positive(fStop, "f-stop");
    positive(focusDistance, "focus distance");
    positive(filmbackWidthMm, "filmback width (mm)");
    positive(sceneUnitMetres, "scene unit (metres)");
    if (imageWidthPx < 1) throw Error("defocus: the image width must be at least 1 pixel");
    if (aperture.blades != 0 && (aperture.blades < 3 || aperture.blades > 64))
        throw Error("defocus: blades must be 0 (disk) or 3 to 64, got " +
                    std::to_string(aperture.blades));
    if (!std::isfinite(aperture.rotationDegrees))
        throw Error("defocus: the aperture rotation is not a finite number");
}

namespace {

/// A positive float or double attribute, or 0.
double positiveAttribute(const Imf::Header& h, const char* name) {
    double v = 0.0;
    if (const auto* f = h.findTypedAttribute<Imf::FloatAttribute>(name))
        v = f->value();
    else if (const auto* d = h.findTypedAttribute<Imf::DoubleAttribute>(name))
        v = d->value();
    return v > 0.0 && std::isfinite(v) ? v : 0.0;
}

} // namespace

DefocusCamera defocusCameraFromHeader(const Imf::Header& header, const DefocusCamera& defaults,
                                      std::vector<std::string>* used) {
    DefocusCamera c = defaults;
    auto note = [&](const char* name) {
        if (used) used->push_back(name);
    };
    if (double v = positiveAttribute(header, "focus")) {
        c.focusDistance = v / c.sceneUnitMetres;
        note("focus");
    }
    if (double v = positiveAttribute(header, "aperture")) {
        c.fStop = v;
        note("aperture");
    }
    for (const char* name : {"effectiveFocalLength", "nominalFocalLength", "pinholeFocalLength"})
        if (double v = positiveAttribute(header, name)) {
            c.focalLengthMm = v;
            note(name);
            break;
        }
    if (const auto* s = header.findTypedAttribute<Imf::V2fAttribute>("sensorOverallDimensions")) {
        const double w = s->value().x;
        if (w > 0.0 && std::isfinite(w)) {
            c.filmbackWidthMm = w;
            note("sensorOverallDimensions");
        }
    }
    return c;
}

} // namespace deep
