"""Build of the engine ``wbc._core`` (pyproject.toml holds the metadata).

The extension is compiled against the headers of the ``pin``, ``proxsuite`` and
``cmeel-eigen`` wheels (``site-packages/cmeel.prefix/include``) and pybind11; Pinocchio is
used header-only, nothing is linked. It is jumper's one implementation of the stack, so it is
required: without a C++17 compiler the install stops with one error naming what to install.
``JUMPER_BUILD_EXT=0`` skips it (a wheel of the Python files and data only: ``wbc`` then
imports, and each controller raises ``CompiledBackendError``). One translation unit, ~4.5 min
and ~3.5 GB peak at -O2.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

try:
    from setuptools.errors import CCompilerError, CompileError
except ImportError:  # setuptools < 59
    from distutils.errors import CCompilerError, CompileError
try:
    from setuptools.modified import newer_group
except ImportError:  # setuptools < 69
    from distutils.dep_util import newer_group

# Pinocchio's variant-based joints need Boost.MPL/Fusion above their default limits
DEFINES = [
    ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
    ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
    ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
    ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
    ("NDEBUG", None),
]


# the engine's headers, globbed so that a new one is never forgotten: a change to any of them
# rebuilds the extension, and they ship in the sdist (setuptools adds ``depends`` to it)
ENGINE_HEADERS = sorted(p.as_posix() for p in Path("wbc/engine").glob("*.hpp"))


def _include_dirs() -> list[str]:
    """cmeel.prefix/include (Pinocchio, ProxSuite, Boost) and its eigen3, and pybind11's."""
    dirs = []
    for entry in sys.path:
        include = Path(entry) / "cmeel.prefix" / "include"
        if include.is_dir() and str(include) not in dirs:
            dirs.append(str(include))
            if (include / "eigen3").is_dir():
                dirs.append(str(include / "eigen3"))
    try:
        import pybind11
    except ImportError:
        raise RuntimeError(
            "jumper: pybind11 not found: it is a build requirement (pip install pybind11, or "
            "build with build isolation)"
        ) from None
    return [*dirs, pybind11.get_include()]


NO_COMPILER = (
    "jumper: its engine wbc._core is C++ and needs a C++17 compiler, which was not found or "
    "failed ({error}). Install one (Debian/Ubuntu: apt-get install g++; Fedora: dnf install "
    "gcc-c++; macOS: xcode-select --install), then pip install jumper again."
)


class EngineBuildExt(build_ext):
    """build_ext of the engine: a missing compiler or headers is one clear error."""

    def run(self):
        """Build, or skip with ``JUMPER_BUILD_EXT=0``."""
        if os.environ.get("JUMPER_BUILD_EXT", "1") == "0":
            print("JUMPER_BUILD_EXT=0: wbc._core not built (wbc's controllers will not run)")
            return
        super().run()

    def build_extension(self, ext):
        """Compile against the headers found on ``sys.path`` (nothing where it is up to date)."""
        if not (
            self.force or newer_group(ext.sources + ext.depends, self.get_ext_fullpath(ext.name))
        ):
            return super().build_extension(ext)  # up to date: setuptools skips it
        compiler = self.compiler.compiler_cxx[0] if self.compiler.compiler_cxx else "c++"
        if shutil.which(compiler) is None:
            raise RuntimeError(NO_COMPILER.format(error=f"no {compiler} on PATH"))
        ext.include_dirs = _include_dirs() + list(ext.include_dirs)
        missing = [h for h in ("pinocchio", "proxsuite", "Eigen") if not _has(ext, h)]
        if missing:
            raise RuntimeError(
                f"jumper: headers not found: {', '.join(missing)} (they come with the pin, "
                "proxsuite and cmeel-eigen wheels: pip install pin proxsuite cmeel-eigen)"
            )
        try:
            super().build_extension(ext)
        except CompileError as exc:  # the compiler ran and refused the source: not a missing one
            raise RuntimeError(
                f"jumper: the engine (wbc/engine/) failed to compile with {compiler}: {exc} "
                "(its error is printed above; a C++17 compiler is needed)"
            ) from exc
        except CCompilerError as exc:
            raise RuntimeError(NO_COMPILER.format(error=exc)) from exc


def _has(ext, header: str) -> bool:
    return any((Path(d) / header).is_dir() for d in ext.include_dirs)


setup(
    ext_modules=[
        Extension(
            "wbc._core",
            # one translation unit: bindings.cpp includes every header of wbc/engine/
            ["wbc/engine/bindings.cpp"],
            depends=ENGINE_HEADERS,
            define_macros=DEFINES,
            language="c++",
            # -O2 and no -march (Eigen's alignment as the wheels'), -g0: a fifth of the memory
            extra_compile_args=["-std=c++17", "-O2", "-g0", "-fvisibility=hidden"],
        )
    ],
    cmdclass={"build_ext": EngineBuildExt},
)
