# Cross build for arm64 robot computers (Debian 12): Debian's cross compiler
# (crossbuild-essential-arm64) and the :arm64 multiarch packages of every dependency
# (scripts/install_deps.sh --arm64). scripts/build_arm64.sh configures build-arm64/ with it.
#
# No sysroot: Debian's aarch64-linux-gnu-gcc searches the multiarch directories
# (/usr/include/aarch64-linux-gnu, /usr/lib/aarch64-linux-gnu) itself, and CMake's find_package
# looks in /usr/lib/aarch64-linux-gnu/cmake through CMAKE_LIBRARY_ARCHITECTURE. Programs run at
# build time (idlc) are the host's. ctest runs the test binaries under qemu-aarch64-static
# (CMAKE_CROSSCOMPILING_EMULATOR) with the arm64 loader and libraries from multiarch.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# Libraries and headers for the target only; programs from the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
# pkg-config (systemd, OpenSSL's hints) reads the arm64 .pc files only (the host's pkg-config
# would answer with /usr/lib/x86_64-linux-gnu).
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig)

# ctest (and gtest's test discovery) runs the aarch64 programs under qemu-aarch64-static, with
# the arm64 loader and libraries of multiarch (/lib/ld-linux-aarch64.so.1, /usr/lib/aarch64-
# linux-gnu: the Debian runtime a robot has). PROXBASE_EMULATOR tells the tests they run
# emulated (tests/support/limit_malloc.cpp: page faults are then the translator's). qemu's
# default CPU model is "max" (every extension it emulates, the dot product among them);
# QEMU_CPU=cortex-a57 is an ARMv8.0 core without it (tests/proxemics runs both).
find_program(PROXBASE_QEMU_AARCH64 qemu-aarch64-static)
if(PROXBASE_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR /usr/bin/env PROXBASE_EMULATOR=qemu-aarch64
      ${PROXBASE_QEMU_AARCH64})
endif()
