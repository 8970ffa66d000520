# Metrics: Embree ray casting, SSME (protocol 2), closest points, alignment and CD (protocol 3).
# Numbers only: no file is read or written here.
ssme_add_library(ssme_metrics
  SOURCES alignment.cc chamfer.cc closest_point.cc gt_render.cc raycast.cc ssme.cc statistics.cc
  PUBLIC_DEPS ssme_core
  PRIVATE_DEPS embree TBB::tbb nanoflann::nanoflann OpenMP::OpenMP_CXX)
# The SSME hot loop (sqrt of sums of squares, selects of masked lanes) only vectorizes without
# errno handling and trap-preserving control flow. Neither option changes any computed value
# (no reassociation, no reciprocal approximations). -ffp-contract=off: the kernel's multiply-adds
# are explicit fma calls, the same in every clone; the compiler must not fuse others where the
# clone's target has FMA, or the clones' results would differ.
# -Wno-psabi: the kernel's 8-double vector type (ssme.cc, Lanes) would warn that passing it by
# value changes the ABI in the clones without AVX-512; it never crosses a call (always inlined).
set_source_files_properties(ssme.cc PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;-fno-trapping-math;-ffp-contract=off;-Wno-psabi")
# The kernel's x86-64-v4/v3/baseline clones (ssme.cc) run the same source on the same memory; a
# sanitizer build compiles the baseline one only (CMake preset "asan"): the clones tripled the
# file's instrumented compile time (127 s instead of 45 s), the longest step of CI.
option(SSME_KERNEL_CLONES "Compile the SSME kernel for x86-64-v4, x86-64-v3 and baseline x86-64" ON)
if(NOT SSME_KERNEL_CLONES)
  target_compile_definitions(ssme_metrics PRIVATE SSME_NO_KERNEL_CLONES)
endif()
