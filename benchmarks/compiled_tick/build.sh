#!/bin/bash
# Build jumper_cxx against the pin / proxsuite / cmeel-eigen wheels of the venv of
# $JUMPER_CXX_PYTHON (default /tmp/venv-cxx/bin/python); see README.md.
set -euo pipefail
cd "$(dirname "$0")"
PY=${JUMPER_CXX_PYTHON:-/tmp/venv-cxx/bin/python}
PREFIX=$($PY -c 'import cmeel; print(cmeel.__path__[0] + ".prefix")' 2>/dev/null || $PY -c 'import sysconfig; print(sysconfig.get_paths()["platlib"] + "/cmeel.prefix")')
PYBIND=$($PY -m pybind11 --cmakedir)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=$PY \
  -DCMAKE_PREFIX_PATH="$PREFIX;$PYBIND" -DCMEEL_PREFIX="$PREFIX" -DCMAKE_VERBOSE_MAKEFILE=ON
/usr/bin/time -v cmake --build build -j1 2> build/time.log
grep -E "Elapsed|Maximum resident" build/time.log
cp build/jumper_cxx*.so .
