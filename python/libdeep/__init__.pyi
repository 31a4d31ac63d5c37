# Type stubs of the libdeep package (the extension libdeep._libdeep re-exported). Keyword names
# are the C++ options' field names in snake_case; python/tests/test_stubs.py checks that every
# name and parameter here matches the module.
import os
from typing import Any, Callable, Iterator, Literal, Mapping, Sequence, overload

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = str | os.PathLike[str]
BoxLike = Box | tuple[int, int, int, int] | Sequence[int]
# (done, total) on the calling thread; False cancels (Cancelled), None or True continues.
Progress = Callable[[int, int], bool | None]

FLAG_HARD_SURFACE: int
FLAG_MATTE: int
FLAG_ADDITIVE: int
FLAG_PARTIAL_COUNT_MASK: int
FLAG_PARTIAL_COUNT_SHIFT: int
MASK_FULL: int

class Error(RuntimeError): ...
class Cancelled(KeyboardInterrupt): ...

class Box:
    """Integer pixel box, inclusive at both ends; unpacks as (x_min, y_min, x_max, y_max)."""
    @overload
    def __init__(self, x_min: int, y_min: int, x_max: int, y_max: int) -> None: ...
    @overload
    def __init__(self, corners: Sequence[int]) -> None: ...
    @property
    def x_min(self) -> int: ...
    @property
    def y_min(self) -> int: ...
    @property
    def x_max(self) -> int: ...
    @property
    def y_max(self) -> int: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def is_empty(self) -> bool: ...
    def __iter__(self) -> Iterator[int]: ...
    def __len__(self) -> int: ...
    def __getitem__(self, i: int) -> int: ...

class Channel:
    @property
    def name(self) -> str: ...
    @property
    def type(self) -> str:
        """'half', 'float' or 'uint'"""
    @property
    def role(self) -> str:
        """'color', 'alpha' or 'id'"""
    @property
    def alpha(self) -> int:
        """index of the alpha channel a color channel is premultiplied by, -1 if none"""

class ReadLimits:
    max_samples_per_pixel: int
    max_total_samples: int
    max_bytes: int
    max_pixels: int
    def __init__(self, max_samples_per_pixel: int = ..., max_total_samples: int = ...,
                 max_bytes: int = ..., max_pixels: int = ...) -> None: ...

class WorkLimits:
    max_pieces_per_pixel: int
    max_steps_per_pixel: int
    def __init__(self, max_pieces_per_pixel: int = ..., max_steps_per_pixel: int = ...) -> None: ...

class FlatReadLimits:
    max_pixels: int
    max_values: int
    def __init__(self, max_pixels: int = ..., max_values: int = ...) -> None: ...

class PartInfo:
    @property
    def index(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def type(self) -> str: ...
    @property
    def deep(self) -> bool: ...

class Pixel:
    """One pixel's samples; columns are views of the image's memory."""
    @property
    def x(self) -> int: ...
    @property
    def y(self) -> int: ...
    @property
    def begin(self) -> int: ...
    def __len__(self) -> int: ...
    @property
    def z(self) -> npt.NDArray[np.float32]: ...
    @property
    def zback(self) -> npt.NDArray[np.float32]: ...
    @property
    def masks(self) -> npt.NDArray[np.uint64]: ...
    @property
    def flags(self) -> npt.NDArray[np.uint32]: ...
    def channel(self, name: str) -> npt.NDArray[Any]: ...
    def __getitem__(self, name: str) -> npt.NDArray[Any]: ...
    def records(self) -> np.ndarray:
        """structured copy: fields z, zback, mask, flags, then one a channel"""

class DeepImage:
    """A deep image; columns are zero-copy numpy views that keep the image alive. Images never
    change shape from Python: operations that would, return a new image."""
    def __init__(self) -> None: ...
    @staticmethod
    def from_arrays(counts: npt.ArrayLike, *, z: npt.ArrayLike | None = None,
                    zback: npt.ArrayLike | None = None,
                    channels: Mapping[str, npt.ArrayLike | tuple[npt.ArrayLike, str]] | None = None,
                    masks: npt.NDArray[np.uint64] | None = None,
                    flags: npt.ArrayLike | None = None, data_window: BoxLike | None = None,
                    display_window: BoxLike | None = None, state: str = "messy") -> DeepImage: ...
    def copy(self) -> DeepImage: ...
    def __copy__(self) -> DeepImage: ...
    def __deepcopy__(self, memo: dict[Any, Any]) -> DeepImage: ...
    @property
    def data_window(self) -> Box: ...
    @property
    def display_window(self) -> Box: ...
    @display_window.setter
    def display_window(self, window: BoxLike) -> None: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def pixel_count(self) -> int: ...
    @property
    def sample_count(self) -> int: ...
    @property
    def channels(self) -> list[Channel]: ...
    @property
    def channel_names(self) -> list[str]: ...
    def __contains__(self, name: str) -> bool: ...
    def channel(self, name: str) -> npt.NDArray[Any]:
        """float32 (half and float channels) or uint32 (uint) view, one value a sample"""
    def __getitem__(self, name: str) -> npt.NDArray[Any]: ...
    @property
    def z(self) -> npt.NDArray[np.float32]: ...
    @property
    def zback(self) -> npt.NDArray[np.float32]: ...
    @property
    def masks(self) -> npt.NDArray[np.uint64]: ...
    @property
    def flags(self) -> npt.NDArray[np.uint32]: ...
    @property
    def offsets(self) -> npt.NDArray[np.uint64]:
        """read-only, pixel_count + 1 prefix sums of the counts"""
    @property
    def counts(self) -> npt.NDArray[np.uint32]:
        """(height, width) copy"""
    has_z: bool
    has_zback: bool
    has_masks: bool
    depth_type: str
    state: str
    @property
    def compression(self) -> str: ...
    @property
    def memory_bytes(self) -> int: ...
    def pixel_index(self, x: int, y: int) -> int: ...
    def pixel(self, x: int, y: int) -> Pixel: ...
    def _address(self, column: str) -> int: ...

class FlatImage:
    """One float32 plane a channel over the data window; channel(name) is a (height, width)
    view, to_array() a (height, width, channels) copy."""
    def __init__(self, data_window: BoxLike, channel_names: Sequence[str],
                 display_window: BoxLike | None = None) -> None: ...
    @staticmethod
    def from_array(array: npt.ArrayLike, channel_names: Sequence[str], *,
                   data_window: BoxLike | None = None,
                   display_window: BoxLike | None = None) -> FlatImage: ...
    @property
    def data_window(self) -> Box: ...
    @property
    def display_window(self) -> Box: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def channel_names(self) -> list[str]: ...
    def __contains__(self, name: str) -> bool: ...
    def channel(self, name: str) -> npt.NDArray[np.float32]: ...
    def __getitem__(self, name: str) -> npt.NDArray[np.float32]: ...
    def to_array(self, channels: Sequence[str] | None = None) -> npt.NDArray[np.float32]: ...
    def __array__(self, dtype: Any = None) -> np.ndarray: ...
    def _address(self, channel: str) -> int: ...

class _Stats:
    def __init__(self) -> None: ...
    def to_dict(self) -> dict[str, Any]: ...

class StateReport(_Stats):
    unsorted_pixels: int
    overlapping_pixels: int
    state: str

class ImageStats(_Stats):
    pixels: int
    samples: int
    pixels_with_samples: int
    max_samples_per_pixel: int
    mean_samples_per_pixel: float
    mean_samples_per_non_empty_pixel: float
    has_masks: bool
    hard_surface: int
    volumetric: int
    matte: int
    additive: int
    partial_count: int
    unknown_flags: int
    point_samples: int
    volume_samples: int
    bad_depth: int
    mask_coverage: list[int]
    legacy_masks: int
    full_masks: int
    measured: StateReport
    claimed: str

class ValueCounts(_Stats):
    samples: int
    non_finite: int
    alpha_negative: int
    alpha_above_one: int
    nan_depth: int
    reversed_depth: int
    infinite_depth: int
    negative_depth: int
    denormal: int
    any_repaired: bool
    def describe(self) -> str: ...

class FlattenStats(_Stats):
    samples: int
    non_finite_values: int
    alpha_clamped: int
    bad_depths: int

class FlattenDifference(_Stats):
    max: float
    mean: float
    p99: float
    pixels: int
    differing_pixels: int
    channels: list[str]

class TidyStats(_Stats):
    dropped_samples: int
    swapped_depths: int
    endless_volumes: int
    non_finite_values: int
    alpha_clamped: int
    splits: int
    merges: int
    repaired: bool

class CollapseStats(_Stats):
    input_samples: int
    output_samples: int
    copied_samples: int
    layering_repairs: int
    limit_merges: int
    pixels_over_limit: int
    max_merge_cost: float

class DefocusStats(_Stats):
    input_samples: int
    output_samples: int
    locked_samples: int
    volume_pieces: int
    in_focus_samples: int
    clamped_samples: int
    invalid_depth_samples: int
    sanitised_values: int
    max_coc_px: float
    seconds: float

class DeepenStats(_Stats):
    samples: int
    empty_pixels: int
    nan_depths: int

class RecolorStats(_Stats):
    lost_pixels: int
    unreached_alpha: int

class Aperture:
    blades: int
    rotation_degrees: float
    def __init__(self, blades: int = 0, rotation_degrees: float = 0.0) -> None: ...

class DefocusCamera:
    focal_length_mm: float
    f_stop: float
    focus_distance: float
    filmback_width_mm: float
    image_width_px: int
    scene_unit_metres: float
    aperture: Aperture
    def __init__(self, focal_length_mm: float = 50.0, f_stop: float = 2.8,
                 focus_distance: float = 5.0, filmback_width_mm: float = 36.0,
                 image_width_px: int = 0, scene_unit_metres: float = 1.0, blades: int = 0,
                 rotation_degrees: float = 0.0) -> None: ...
    @staticmethod
    def from_header(image: DeepImage, defaults: DefocusCamera | Mapping[str, Any] | None = None
                    ) -> tuple[DefocusCamera, list[str]]: ...
    def lens_radius(self) -> float: ...
    def pixels_per_unit(self) -> float: ...
    def coc_scale_pixels(self, depth: float) -> float: ...
    def coc_radius_pixels(self, depth: float) -> float: ...
    def validate(self) -> None: ...

class SampleSelection:
    id_channel: str
    id_value: int
    use_depth: bool
    near: float
    far: float
    depth_outside: bool
    invert: bool
    def __init__(self, *, id_channel: str = "", id_value: int = 0, use_depth: bool = False,
                 near: float = 0.0, far: float = 0.0, depth_outside: bool = False,
                 invert: bool = False) -> None: ...
    @staticmethod
    def all() -> SampleSelection: ...
    @staticmethod
    def by_id(channel: str, value: int) -> SampleSelection: ...
    @staticmethod
    def by_depth(near: float, far: float, outside: bool = False) -> SampleSelection: ...

class Affine2D:
    a: float
    b: float
    c: float
    d: float
    e: float
    f: float
    def __init__(self, a: float = 1.0, b: float = 0.0, c: float = 0.0, d: float = 0.0,
                 e: float = 1.0, f: float = 0.0) -> None: ...
    @staticmethod
    def translate(tx: float, ty: float) -> Affine2D: ...
    @staticmethod
    def scale(sx: float, sy: float, cx: float, cy: float) -> Affine2D: ...
    @staticmethod
    def rotate(degrees: float, cx: float, cy: float) -> Affine2D: ...
    def after(self, first: Affine2D) -> Affine2D: ...
    def determinant(self) -> float: ...
    def inverse(self) -> Affine2D: ...
    def __iter__(self) -> Iterator[float]: ...

SelectionLike = SampleSelection | Mapping[str, Any] | None
LimitsLike = WorkLimits | Mapping[str, int] | None
AffineLike = Affine2D | Sequence[float]

def mask_to_grid(mask: int | npt.NDArray[np.uint64]) -> npt.NDArray[np.bool_]:
    """grid[sy, sx] = bit sy * 8 + sx (row 0 is the bottom row of subpixels)"""
def grid_to_mask(grid: npt.ArrayLike) -> int | npt.NDArray[np.uint64]: ...

def read(path: PathLike, part: int | str = 0, *, limits: ReadLimits | Mapping[str, int] | None = None,
         threads: int = 0) -> DeepImage: ...
def read_sample_counts(path: PathLike, part: int | str = 0, *,
                       limits: ReadLimits | Mapping[str, int] | None = None, threads: int = 0
                       ) -> tuple[npt.NDArray[np.uint32], Box, Box]: ...
def write(path: PathLike, image: DeepImage, *, compression: str = "zips",
          keep_compression: bool = False, tiled: bool = False, tile_width: int = 64,
          tile_height: int = 64, write_masks: bool = False, half: bool = False,
          threads: int = 0) -> None: ...
def list_parts(path: PathLike) -> list[PartInfo]: ...
def read_flat(path: PathLike, *, limits: FlatReadLimits | Mapping[str, int] | None = None
              ) -> FlatImage: ...
def write_flat(path: PathLike, image: FlatImage, *, compression: str = "zip",
               half: bool = False) -> None: ...

def stats(image: DeepImage, *, threads: int = 0) -> ImageStats: ...
def measure_state(image: DeepImage, *, threads: int = 0) -> StateReport: ...
def count_values(image: DeepImage, *, threads: int = 0) -> ValueCounts: ...
def info(path: PathLike, part: int | str | None = None, *, threads: int = 0) -> list[dict[str, Any]]:
    """what `exrdeepinfo --json` prints, one dict a deep part"""

@overload
def flatten(image: DeepImage, *, mode: str = "analytic", steps: int = 4, filter: str = "box",
            filter_width: float = 0.0, channels: Sequence[str] | None = None, depth: bool = True,
            legacy: bool = False, threads: int = 0, limits: LimitsLike = None,
            progress: Progress | None = None, return_stats: bool = False) -> FlatImage: ...
@overload
def flatten(image: DeepImage, *, mode: str = "analytic", steps: int = 4, filter: str = "box",
            filter_width: float = 0.0, channels: Sequence[str] | None = None, depth: bool = True,
            legacy: bool = False, threads: int = 0, limits: LimitsLike = None,
            progress: Progress | None = None, return_stats: bool = True
            ) -> tuple[FlatImage, FlattenStats]: ...
def flatten_difference(a: DeepImage, b: DeepImage, *, channels: Sequence[str] | None = None,
                       threads: int = 0) -> FlattenDifference: ...

def merge(images: Sequence[DeepImage], *, mattes: Sequence[DeepImage] | None = None,
          tidy: bool = False, threads: int = 0, limits: LimitsLike = None,
          progress: Progress | None = None) -> DeepImage: ...
def holdout(image: DeepImage, holdout: DeepImage, *, threads: int = 0,
            limits: LimitsLike = None, progress: Progress | None = None,
            method: Literal["exact", "average", "front"] = "exact") -> DeepImage: ...
@overload
def tidy(image: DeepImage, *, threads: int = 0, limits: LimitsLike = None,
         progress: Progress | None = None, return_stats: bool = False) -> DeepImage: ...
@overload
def tidy(image: DeepImage, *, threads: int = 0, limits: LimitsLike = None,
         progress: Progress | None = None, return_stats: bool = True
         ) -> tuple[DeepImage, TidyStats]: ...

def collapse(image: DeepImage, *, preset: str = "exact", depth_tolerance: float | None = ...,
             depth_relative: bool = ..., by_id: bool = ..., normal_tolerance: float | None = ...,
             color_tolerance: float | None = ..., alpha_tolerance: float | None = ...,
             max_samples: int = ..., id_channel: str = ..., normal_channels: Sequence[str] = ...,
             threads: int = 0, limits: LimitsLike = None, progress: Progress | None = None
             ) -> tuple[DeepImage, CollapseStats]:
    """keywords left at ... keep the preset's value; a tolerance of None is absent"""

def defocus(image: DeepImage, camera: DefocusCamera | Mapping[str, Any], *, method: str = "scatter",
            quality: int = 8, max_radius_px: float = 32.0, depth_tolerance: float = 0.01,
            stack_tolerance_px: float = 1.0, value_tolerance: float = 0.02,
            volume_slice_px: float = 0.5, volume_slice_ratio: float = 0.5,
            id_channel: str = "id",
            extend_borders: bool = True, threads: int = 0, progress: Progress | None = None,
            return_stats: bool = False) -> DeepImage | tuple[DeepImage, DefocusStats]: ...

def transform(image: DeepImage, matrix: AffineLike | None = None, *,
              translate: Sequence[float] | None = None,
              scale: float | Sequence[float] | None = None, rotate: float | None = None,
              center: Sequence[float] | None = None, filter: str = "nearest", box_points: int = 4,
              threads: int = 0, max_pixels: int = ..., progress: Progress | None = None
              ) -> DeepImage: ...
def transformed_window(window: BoxLike, matrix: AffineLike) -> Box: ...

def select(image: DeepImage, selection: SelectionLike = None) -> npt.NDArray[np.bool_]: ...
def crop(image: DeepImage, box: BoxLike | None = None, *, depth: tuple[float, float] | None = None,
         keep_outside: bool = False, threads: int = 0) -> DeepImage: ...
def set_flags(image: DeepImage, bits: int, on: bool = True, *, selection: SelectionLike = None,
              threads: int = 0) -> int: ...
def set_matte(image: DeepImage, matte: bool = True, *, selection: SelectionLike = None,
              threads: int = 0) -> int: ...
def set_hard_surface(image: DeepImage, hard: bool = True, *, selection: SelectionLike = None,
                     threads: int = 0) -> int: ...
def premultiply_coverage(image: DeepImage, *, threads: int = 0) -> None: ...
def unpremultiply_coverage(image: DeepImage, *, threads: int = 0) -> None: ...

def deepen(flat: FlatImage, *, z_channel: str = "", constant_depth: bool = False,
           depth: float = 1.0, premultiplied: bool = True, full_mask: bool = False,
           hard_surface: bool = False, threads: int = 0, return_stats: bool = False
           ) -> DeepImage | tuple[DeepImage, DeepenStats]: ...
def recolor(image: DeepImage, beauty: FlatImage, *, target_alpha: bool = False,
            distribution: str = "alpha", threads: int = 0, limits: LimitsLike = None,
            return_stats: bool = False
            ) -> DeepImage | tuple[DeepImage, RecolorStats]: ...
