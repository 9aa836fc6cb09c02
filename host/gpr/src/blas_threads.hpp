#pragma once
// One BLAS thread for this library's LAPACK and BLAS calls (internal to host/gpr).

namespace granular::gpr::detail {

/// Makes OpenBLAS (Debian's libblas.so.3 / liblapack.so.3 with libopenblas0-pthread) run its
/// calls on the caller's thread, once per process; a no-op for the reference BLAS. The
/// matrices here are at most a few thousand rows, where OpenBLAS's threads gain nothing, and
/// its pool spin-waits for work: beside other busy processes (the EGM stream of the same
/// host, a second test) a 1.5 s fit took 25 s. OPENBLAS_NUM_THREADS in the environment
/// still wins when it is set.
void use_one_blas_thread();

}  // namespace granular::gpr::detail
