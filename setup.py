"""Build of the optional compiled backend ``wbc._core`` (pyproject.toml holds the metadata).

The extension is compiled against the headers of the ``pin``, ``proxsuite`` and
``cmeel-eigen`` wheels (``site-packages/cmeel.prefix/include``) and pybind11; Pinocchio is
used header-only, nothing is linked. It is optional: without a compiler, without the headers,
or on any build error, the install goes on without it and ``wbc`` runs in pure Python
(``wbc.compiled_available()`` is False, ``wbc.compiled_import_error()`` says why).
``JUMPER_BUILD_EXT=0`` skips it; with ``CI`` or ``JUMPER_REQUIRE_EXT=1`` set, a failed build
fails the install. One translation unit, ~1.5 min and ~3.5 GB peak at -O2.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

# Pinocchio's variant-based joints need Boost.MPL/Fusion above their default limits
DEFINES = [
    ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
    ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
    ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
    ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
    ("NDEBUG", None),
]


def _include_dirs() -> list[str]:
    """cmeel.prefix/include (Pinocchio, ProxSuite, Boost) and its eigen3, and pybind11's."""
    dirs = []
    for entry in sys.path:
        include = Path(entry) / "cmeel.prefix" / "include"
        if include.is_dir() and str(include) not in dirs:
            dirs.append(str(include))
            if (include / "eigen3").is_dir():
                dirs.append(str(include / "eigen3"))
    import pybind11

    return [*dirs, pybind11.get_include()]


class OptionalBuildExt(build_ext):
    """build_ext that warns instead of failing: the package works without the extension."""

    def run(self):
        """Build, or skip with ``JUMPER_BUILD_EXT=0``; a failure is a warning."""
        if os.environ.get("JUMPER_BUILD_EXT", "1") == "0":
            print("JUMPER_BUILD_EXT=0: wbc._core not built (pure-Python backend)")
            return
        try:
            super().run()
        except Exception as exc:  # no compiler, missing headers, ...
            self._warn(exc)

    def build_extension(self, ext):
        """Compile against the headers found on ``sys.path``; a failure is a warning."""
        try:
            ext.include_dirs = _include_dirs() + list(ext.include_dirs)
            missing = [h for h in ("pinocchio", "proxsuite", "Eigen") if not _has(ext, h)]
            if missing:
                raise RuntimeError(f"headers not found: {', '.join(missing)}")
            super().build_extension(ext)
        except Exception as exc:
            self._warn(exc)

    @staticmethod
    def _warn(exc):
        # where the backend is required (CI, or JUMPER_REQUIRE_EXT=1), a failed build fails the
        # install, with the compiler's output, instead of a warning pip hides without -v
        if os.environ.get("JUMPER_REQUIRE_EXT") == "1" or os.environ.get("CI"):
            raise exc
        print(
            f"WARNING: wbc._core (compiled backend) not built: {type(exc).__name__}: {exc}; "
            "wbc runs in pure Python",
            file=sys.stderr,
        )


def _has(ext, header: str) -> bool:
    return any((Path(d) / header).is_dir() for d in ext.include_dirs)


setup(
    ext_modules=[
        Extension(
            "wbc._core",
            ["wbc/_core.cpp"],
            depends=["wbc/_faces.hpp"],
            define_macros=DEFINES,
            language="c++",
            # -O2 and no -march (Eigen's alignment as the wheels'), -g0: a fifth of the memory
            extra_compile_args=["-std=c++17", "-O2", "-g0", "-fvisibility=hidden"],
            optional=True,
        )
    ],
    cmdclass={"build_ext": OptionalBuildExt},
)
