// The C interface of the deeptools_oiio module: the only code of the tools that links
// OpenImageIO, loaded with dlopen on first use (oiio_module.h) so that a tool reading and writing
// EXR only never maps OpenImageIO and its ~250 dependencies. Plain C types only; no C++ exception
// crosses this boundary (each entry point catches everything and reports it in `error`).
#pragma once

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Bumped whenever a declaration below changes; the loader refuses a module of another version.
#define DEEPTOOLS_OIIO_ABI 1

/// Windows are inclusive pixel boxes, as in OpenEXR.
typedef struct DeeptoolsBox {
    int minX, minY, maxX, maxY;
} DeeptoolsBox;

/// A flat image of float planes (plane c holds channel c over the data window, row by row).
typedef struct DeeptoolsFlatView {
    DeeptoolsBox dataWindow;
    DeeptoolsBox displayWindow;
    int channels;
    const char* const* names;   ///< `channels` names
    const float* const* planes; ///< `channels` planes of width * height values
} DeeptoolsFlatView;

/// Called by deeptools_oiio_read_flat once the image's layout is known: fills `planes` (one
/// pointer per channel, each to width * height floats) and returns 0, or returns nonzero to abort
/// (the caller keeps its own reason; the read then returns DEEPTOOLS_OIIO_ABORTED).
typedef int (*DeeptoolsAllocate)(void* context, const DeeptoolsBox* dataWindow,
                                 const DeeptoolsBox* displayWindow, int channels,
                                 const char* const* names, float** planes);

enum { DEEPTOOLS_OIIO_OK = 0, DEEPTOOLS_OIIO_FAILED = 1, DEEPTOOLS_OIIO_ABORTED = 2 };

/// Returns DEEPTOOLS_OIIO_ABI.
int deeptools_oiio_abi(void);

/// Reads subimage 0 of a flat image in any format OpenImageIO reads, as float. On failure returns
/// DEEPTOOLS_OIIO_FAILED with a one-line message (naming `path`) in `error`.
int deeptools_oiio_read_flat(const char* path, DeeptoolsAllocate allocate, void* context,
                             char* error, size_t errorSize);

/// Writes a display-referred PNG/TIFF/JPEG (by the extension of `path`) of the display window of
/// `image`, whose channels are already the ones to write (R, G, B and maybe A, premultiplied,
/// linear): transparent black outside the data window, unpremultiplied with the sRGB transfer
/// unless `linear`, `bits` 8 or 16 per channel. On failure returns DEEPTOOLS_OIIO_FAILED with a
/// message in `error`.
int deeptools_oiio_write_display(const char* path, const DeeptoolsFlatView* image, int linear,
                                 int bits, char* error, size_t errorSize);

#ifdef __cplusplus
}
#endif
