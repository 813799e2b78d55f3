#!/bin/bash
# Build and install ICSC (intel/systemc-compiler) from a source tree against Debian 12's LLVM 19.
#   scripts/synth/build_icsc.sh ICSC_SRC ICSC_HOME [JOBS]
# ICSC_SRC: a clean checkout of intel/systemc-compiler (git clone https://github.com/intel/systemc-compiler);
# ICSC_HOME: where it is installed (outside the repository, e.g. ~/.cache/ptp-icsc).
# Needs (Debian): clang-19 llvm-19-dev libclang-19-dev libclang-cpp19-dev libzstd-dev libprotobuf-dev
# protobuf-compiler cmake g++. ICSC_SOURCE_REV names the source revision when SRC is no git checkout.
#
# ICSC's own install.sh downloads and builds LLVM 18.1.8 and protobuf; we build against the Debian
# packages instead, with no change to ICSC's sources. What differs from install_icsc.sh, and why:
#  - LLVM_VER is Debian's exact LLVM version (llvm-config-19 --version, 19.1.7 on Debian 12):
#    ICSC's CMakeLists asks find_package(LLVM $LLVM_VER EXACT);
#  - CMAKE_PREFIX_PATH points at /usr/lib/llvm-19 (Debian's LLVMConfig.cmake / ClangConfig.cmake);
#  - the installed SVCConfig.cmake looks for clang's internal headers in
#    $ICSC_HOME/lib/clang/$LLVM_VER/include; Debian keeps them in /usr/lib/llvm-19/lib/clang/19, so a
#    symbolic link is made there (nothing is copied);
#  - an env file $ICSC_HOME/ptp-env.sh replaces ICSC's setenv.sh (which hard-codes LLVM_VER=18.1.8).
set -euo pipefail
SRC=${1:?usage: build_icsc.sh ICSC_SRC ICSC_HOME [JOBS]}
HOME_DIR=${2:?usage: build_icsc.sh ICSC_SRC ICSC_HOME [JOBS]}
JOBS=${3:-2}
SRC=$(cd "$SRC" && pwd)
[ -f "$SRC/sc_tool/CMakeLists.txt" ] || { echo "build_icsc.sh: $SRC is not an ICSC source tree (no sc_tool/CMakeLists.txt)" >&2; exit 2; }
command -v llvm-config-19 >/dev/null || { echo "build_icsc.sh: llvm-config-19 not found: apt-get install llvm-19-dev libclang-19-dev libclang-cpp19-dev clang-19 libzstd-dev" >&2; exit 2; }
command -v protoc >/dev/null || { echo "build_icsc.sh: protoc not found: apt-get install protobuf-compiler libprotobuf-dev" >&2; exit 2; }
mkdir -p "$HOME_DIR"
HOME_DIR=$(cd "$HOME_DIR" && pwd)
LLVM_PREFIX=$(llvm-config-19 --prefix)
export LLVM_VER=$(llvm-config-19 --version)
export ICSC_HOME=$HOME_DIR
export CMAKE_PREFIX_PATH=$LLVM_PREFIX:$ICSC_HOME
BUILD=${ICSC_BUILD_DIR:-$HOME_DIR/build_icsc_rel}
cp -f "$SRC/systemc/PostInstall.cmake" "$SRC/PostInstall.cmake" 2>/dev/null || true
cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$ICSC_HOME" \
  -DCMAKE_CXX_STANDARD=20 -DLLVM_DIR="$LLVM_PREFIX/lib/cmake/llvm" -DClang_DIR="$LLVM_PREFIX/lib/cmake/clang"
cmake --build "$BUILD" -j"$JOBS"
cmake --install "$BUILD"
mkdir -p "$ICSC_HOME/lib/clang"
ln -sfn "$LLVM_PREFIX/lib/clang/$(llvm-config-19 --version | cut -d. -f1)" "$ICSC_HOME/lib/clang/$LLVM_VER"
cat > "$ICSC_HOME/ptp-env.sh" <<ENV
# written by ptp scripts/synth/build_icsc.sh: ICSC built from $SRC against Debian LLVM $LLVM_VER
export LLVM_VER=$LLVM_VER
export ICSC_HOME=$ICSC_HOME
export CMAKE_PREFIX_PATH=$LLVM_PREFIX:$ICSC_HOME
export LD_LIBRARY_PATH=\${LD_LIBRARY_PATH:+\$LD_LIBRARY_PATH:}$ICSC_HOME/lib64:$ICSC_HOME/lib
export ICSC_SOURCE_REV=${ICSC_SOURCE_REV:-$( (git -C "$SRC" rev-parse HEAD 2>/dev/null) || echo unknown)}
ENV
echo "build_icsc.sh: ICSC installed in $ICSC_HOME (LLVM $LLVM_VER); source $ICSC_HOME/ptp-env.sh"
