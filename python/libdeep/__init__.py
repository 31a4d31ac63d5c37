from ._libdeep import *  # noqa: F401,F403
from ._libdeep import __version__  # noqa: F401
