#!/usr/bin/env python3
"""numpy analysis of a deep image: the histogram of samples a pixel, the histogram of depth, and
the coverage of one object id (how much of each pixel that object covers in the composite).

    PYTHONPATH=build/python python3 samples/python/analysis.py shot.exr --id-channel id --id 7

Coverage is exact, per subpixel with masks, in front-to-back order: a copy of the image gets an
extra colour channel holding the object's alpha (the sample's A where its id matches, else 0);
flattening composites it like colour premultiplied by A, so its flattened value is the alpha the
object contributes to the pixel, with everything in front of it taken into account.
"""

import argparse

import numpy as np

import libdeep


def samples_histogram(image):
    """counts[n] = number of pixels with n samples."""
    return np.bincount(image.counts.ravel())


def depth_histogram(image, bins=10):
    """(counts, edges) of the finite front depths."""
    z = image.z[np.isfinite(image.z)]
    return np.histogram(z, bins=bins)


def id_coverage(image, id_channel, object_id):
    """(height, width) float32: the alpha object `object_id` contributes to each pixel."""
    ids = image.channel(id_channel)
    alpha = image.channel("A")
    columns = {name: (image[name], c.type) for name, c in zip(image.channel_names, image.channels)}
    columns["coverage"] = (np.where(ids == object_id, alpha, 0).astype(np.float32), "float")
    tagged = libdeep.DeepImage.from_arrays(
        image.counts, z=image.z, zback=image.zback, masks=image.masks, flags=image.flags,
        channels=columns, data_window=image.data_window, display_window=image.display_window)
    return libdeep.flatten(tagged, channels=["coverage"], depth=False).channel("coverage")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("file", help="deep EXR file")
    parser.add_argument("--id-channel", default="id", help="uint channel of object ids")
    parser.add_argument("--id", type=int, help="object id (default: the one with most samples)")
    parser.add_argument("--bins", type=int, default=10, help="depth histogram bins")
    args = parser.parse_args(argv)
    image = libdeep.read(args.file)

    print(f"{args.file}: {image.width}x{image.height}, {image.sample_count} samples")
    print("samples a pixel: pixels")
    for n, pixels in enumerate(samples_histogram(image)):
        if pixels:
            print(f"  {n:4d}: {pixels}")
    counts, edges = depth_histogram(image, args.bins)
    print("depth: samples")
    for c, lo, hi in zip(counts, edges[:-1], edges[1:]):
        print(f"  {lo:10.4g} .. {hi:10.4g}: {c}")

    if args.id_channel in image:
        ids = image.channel(args.id_channel)
        values, counts = np.unique(ids, return_counts=True)
        object_id = args.id if args.id is not None else int(values[counts.argmax()])
        coverage = id_coverage(image, args.id_channel, object_id)
        covered = np.argwhere(coverage > 0)
        print(f"id {object_id} ({args.id_channel}): {int((ids == object_id).sum())} samples, "
              f"covers {coverage.sum():.2f} pixels' worth in {len(covered)} pixels", end="")
        if len(covered):
            (r0, c0), (r1, c1) = covered.min(0), covered.max(0)
            x0, y0, _, _ = image.data_window
            print(f", within ({x0 + c0}, {y0 + r0}) - ({x0 + c1}, {y0 + r1})")
        else:
            print()


if __name__ == "__main__":
    main()
