"""The version of usvcore (one place; ``usvcore.__version__`` and the files it writes read it)."""

__version__ = "0.1.0"
