from .run import PLUGIN  # noqa: F401
