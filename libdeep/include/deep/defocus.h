// Deep camera defocus (the paper's DeepCamDefocus): thin-lens depth of field on a deep image, so
// that a blurred foreground edge reveals the background samples it hid. A sample at depth z is
// spread over its circle of confusion r(z) = A |1/F - 1/z| P pixels (lens radius A, focus
// distance F, P pixels per unit at depth 1; DefocusCamera), a disk or an N-blade polygon, on the
// subpixel lattice, energy conserved; the scattered pieces become deep samples with masks whose
// occlusion flatten() resolves by depth. The result does not depend on the thread count; cost
// grows with the square of the largest CoC. The rules (lattice footprints, stacks, layers,
// gather previews, borders) and the validation against a thin-lens render: docs/defocus.md.
#pragma once

#include <deep/deep_image.h>
#include <deep/flat_image.h>
#include <deep/flatten.h>
#include <deep/run_options.h>
#include <deep/work_limits.h>

#include <OpenEXR/ImfHeader.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace deep {

struct Aperture {
    int blades = 0;             ///< 0 = disk; 3..64 = regular polygon with that many blades
    double rotationDegrees = 0; ///< polygon rotation, counter-clockwise on screen
};

/// The thin-lens camera the defocus simulates. Units are in the names.
struct DefocusCamera {
    double focalLengthMm = 50.0;
    double fStop = 2.8;            ///< f-number N: aperture diameter = focal length / N
    double focusDistance = 5.0;    ///< depth of the plane in focus, scene units (like Z)
    double filmbackWidthMm = 36.0; ///< horizontal filmback (sensor) width
    int imageWidthPx = 0;          ///< 0: defocus() uses the image's display window width
    double sceneUnitMetres = 1.0;  ///< metres per scene unit (the renderer's units are metres)
    Aperture aperture;

    /// Lens (aperture) radius in scene units: focalLengthMm * 1e-3 / (2 fStop) / sceneUnitMetres.
    double lensRadius() const;
    /// Pixels per unit of the screen plane at depth 1: imageWidthPx * focalLengthMm /
    /// filmbackWidthMm.
    double pixelsPerUnit() const;
    /// Signed circle-of-confusion scale in pixels at `depth` (scene units): positive behind the
    /// focus plane, negative in front, 0 on it; 0 for depth <= 0 or NaN (+inf: at infinity).
    double cocScalePixels(double depth) const;
    /// Radius of the circle of confusion in pixels at `depth` (|cocScalePixels|).
    double cocRadiusPixels(double depth) const;
    /// Throws Error naming the first bad value (non-positive or non-finite lengths, f-stop,
    /// focus distance, image width; blades not 0 or 3..64).
    void validate() const;
};

/// Header attributes that set camera values, all optional (OpenEXR standard attribute names):
/// `focus` (float or double, metres: divided by sceneUnitMetres), `aperture` (f-stops),
/// `effectiveFocalLength`, else `nominalFocalLength`, else `pinholeFocalLength` (mm), and
/// `sensorOverallDimensions` (V2f, mm: x is the filmback width). Values from `defaults` stay
/// where the header has none (or a non-positive one); `used` (optional) gets the names read.
DefocusCamera defocusCameraFromHeader(const Imf::Header& header, const DefocusCamera& defaults,
                                      std::vector<std::string>* used = nullptr);

enum class DefocusMethod {
    Scatter, ///< exact footprints on the subpixel grid (the default)
    Gather,  ///< whole-pixel footprints, one sample per layer a pixel (fast previews)
};

struct DefocusOptions {
    DefocusMethod method = DefocusMethod::Scatter;
    /// Scatter: lattice cells per pixel side for footprints of a pixel or more, 1, 2, 4 or 8
    /// (8 = every subpixel).
    int quality = 8;
    float maxRadiusPx = 32.0f;    ///< circles of confusion are clamped to this radius (pixels)
    float depthTolerance = 0.01f; ///< relative depth gap within which pieces form one layer
    /// Samples of one pixel, one behind the other, whose signed CoC scales differ by at most this
    /// (pixels) move together: composited front to back before scattering. 0: all kept apart.
    float stackTolerancePx = 1.0f;
    /// Subpixels of one layer whose alpha and values (premultiplied) all agree within this share
    /// one output sample (their mean). 0: only equal values share a sample.
    float valueTolerance = 0.02f;
    /// Thick volume samples are cut in depth wherever their signed CoC scale crosses a multiple
    /// of this (pixels), on one grid for the whole image; pieces of one slice add up as a layer,
    /// slices composite front to back (docs/defocus.md, "Volumes"). 0: not cut.
    float volumeSlicePx = 0.5f;
    /// Where the CoC is large the slices grow with it: a step is this fraction of the CoC where
    /// that is more than volumeSlicePx (docs/defocus.md, "Fewer slices where the blur is large").
    /// 0: steps of volumeSlicePx everywhere.
    float volumeSliceRatio = 0.5f;
    std::string idChannel = "id"; ///< UINT channel separating surfaces, when the image has it
    /// The image continues beyond its data window by repeating its edge pixels, so that borders
    /// get what the scene outside would scatter in (else they darken, and energy is conserved).
    bool extendBorders = true;
    int threads = 0;           ///< 0 = all cores; the result does not depend on it
    ProgressCallback progress; ///< in output rows (run_options.h)
    /// Per-pixel bounds (work_limits.h); a pixel over one makes defocus throw Error naming it.
    /// Pieces: the samples one input pixel's thick volume samples are cut into by the slices.
    /// Steps: 64 (the subpixels it is summed into) for every scattered piece that reaches one
    /// output pixel, so the default 2^26 allows 2^20 pieces an output pixel.
    WorkLimits limits;
};

struct DefocusStats {
    std::uint64_t inputSamples = 0;
    std::uint64_t outputSamples = 0;
    std::uint64_t lockedSamples = 0;       ///< input samples composited into stacks first
    std::uint64_t volumePieces = 0;        ///< samples thick volume samples became, cut into slices
    std::uint64_t inFocusSamples = 0;      ///< footprint of one subpixel: kept as they were
    std::uint64_t clampedSamples = 0;      ///< CoC above maxRadiusPx, clamped
    std::uint64_t invalidDepthSamples = 0; ///< NaN depth (dropped) or depth <= 0 (kept in place)
    std::uint64_t sanitisedValues = 0;     ///< non-finite values (as 0) and alphas clamped to [0,1]
    double maxCocPx = 0.0;                 ///< largest CoC radius met (before clamping)
    double seconds = 0.0;                  ///< wall time of defocus()
};

/// Defocuses `image` through `camera` (see the header comment). The result has the input's
/// windows, channels (same types) and header, subpixel masks, samples sorted by (Z, ZBack) in
/// every pixel (DeepState::Sorted). Throws Error for a bad camera or option.
DeepImage defocus(const DeepImage& image, const DefocusCamera& camera,
                  const DefocusOptions& options = {}, DefocusStats* stats = nullptr);

/// defocus() then flatten(): the conventional depth-of-field image. `flattenOptions.threads` 0
/// takes `options.threads`.
FlatImage defocusFlat(const DeepImage& image, const DefocusCamera& camera,
                      const DefocusOptions& options = {}, FlattenOptions flattenOptions = {},
                      DefocusStats* stats = nullptr);

} // namespace deep
