// Deep camera defocus (the paper's DeepCamDefocus): thin-lens depth of field applied to a deep
// image, so that a blurred foreground edge reveals the background samples it hid.
//
// Camera. A thin lens of focal length f (mm) at f-number N focused at depth F (scene units, the
// deep image's Z: distance along the view axis). With one scene unit = u metres the lens radius
// is A = f * 1e-3 / (2 N) / u scene units, and the image has P = W * f / w pixels per unit of
// the screen plane at depth 1 (W the image width in pixels, w the filmback width in mm: the
// horizontal field of view is 2 atan(w / 2f)). A point at depth z is seen from lens point L
// (on the unit aperture) shifted on screen by A (1/F - 1/z) P L pixels, so its circle of
// confusion has radius
//
//     r(z) = A * |1/F - 1/z| * P   pixels,
//
// exactly the renderer's CameraModel::confusionRadiusPixels (docs/renderer.md), which is why
// defocusing a pinhole deep render can be checked against the renderer's own thin-lens render.
// The signed scale k(z) = A (1/F - 1/z) P is positive behind the focus plane and negative in
// front: there the aperture's image is turned by 180 degrees (matters for odd polygons).
//
// Aperture: a disk, or a regular polygon of N >= 3 blades inscribed in the disk (vertices on the
// lens radius), `rotationDegrees` counter-clockwise on screen, 0 putting a vertex straight up in
// the bokeh of points behind the focus plane. No aperture image (left out).
//
// Scatter (the default). Every sample is spread over its circle of confusion, with its subpixel
// coverage, on a lattice of L x L cells a pixel, L = `quality` (8: the subpixel grid). Each cell
// of the sample's pixel it covers (its subpixels counted) is a point; the point's footprint of
// radius s = L r(z) cells is the blend, by t = s - floor(s), of the lattice footprints of radius
// floor(s) and floor(s) + 1 (the cell centres inside the aperture shape at that scale), each
// cell of a footprint of n getting 1/n of the point's share: energy normalised (a point of
// colour c keeps total c), and continuous in depth (no seams where a tilted surface crosses a
// lattice radius). Samples blurred by less than 1/1000 subpixel stay exactly as they were, with
// their mask; samples blurred by less than a pixel use L = 8, by more than two pixels L =
// quality, in between a blend of the two. Lower quality rasterises the wider footprints in 2x2,
// 4x4 or whole-pixel blocks of subpixels: less work a piece, coarser masks.
//
// Stacks. Two samples of one pixel, one behind the other, whose circles of confusion are nearly
// the same (signed scales within `stackTolerancePx`) move together through the lens: from every
// lens point the nearer keeps hiding the farther (a card's back face behind its front face).
// Such runs are composited front to back per subpixel into one sample first; scattered apart,
// the farther one would come out as an independent layer behind the nearer's blurred edge.
//
// Occlusion. In each output pixel the scattered pieces are grouped into layers: pieces of one
// surface add up (they see disjoint parts of the lens), distinct surfaces occlude by depth.
// Sorted by (flags, id, depth), pieces chain into one run while the depth gap stays within
// `depthTolerance` times the depth; pieces of different flags (hard surface, volume, matte;
// additive fragments are baked with their partial weight) or ids (the `idChannel`, when the
// image has it) never share a layer. Inside a run, a piece strictly behind a piece of the same
// source pixel with an overlapping mask (two surfaces along one pinhole ray) goes to a parallel
// layer behind. A layer's pieces are summed per subpixel (alpha above 1 is normalised to 1 with
// its colour), and each layer becomes deep samples: subpixels whose values all fall in one cell
// of a grid of `valueTolerance` share one sample (mask = those subpixels, values = their mean,
// Z and ZBack = the layer's depth range, so volumes keep their extent). Flattening then resolves
// the layers against each other by depth, per subpixel, exactly as flatten() does.
//
// Gather (previews). Each sample is one point at its pixel centre, its footprint counted in whole
// pixels; each layer of an output pixel is one whole-pixel sample. Several times faster, and
// blocky at subpixel scale; in-focus samples still keep their masks.
//
// The CoC used for a thick sample is the one at its middle depth. Samples with a NaN depth are
// dropped (flatten drops them too), samples at depth <= 0 are kept in place, and samples at
// +inf get the CoC of infinity. The output has the input's windows; what would scatter in from
// beyond the border comes from the edge pixels repeated (`extendBorders`), else borders darken.
// Multithreaded over output rows; every output pixel depends on the input only, so the result
// is identical for any thread count. Cost grows with the square of the largest CoC.
#pragma once

#include <deep/deep_image.h>
#include <deep/flat_image.h>
#include <deep/flatten.h>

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
    std::string idChannel = "id"; ///< UINT channel separating surfaces, when the image has it
    /// The image continues beyond its data window by repeating its edge pixels, so that borders
    /// get what the scene outside would scatter in (else they darken, and energy is conserved).
    bool extendBorders = true;
    int threads = 0; ///< 0 = all cores; the result does not depend on it
    /// Called after each output row (from worker threads): rows done, total rows.
    std::function<void(std::size_t done, std::size_t total)> progress;
};

struct DefocusStats {
    std::uint64_t inputSamples = 0;
    std::uint64_t outputSamples = 0;
    std::uint64_t lockedSamples = 0;       ///< input samples composited into stacks first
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
