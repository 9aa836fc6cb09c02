# host/gpr: Gaussian-process regression of scooping and pouring outcomes, the hyperparameter
# fit, the inverse solver, model files and the `granular model` commands.
# The top-level find_package(NLopt) may resolve to Debian's C config (NLopt::nlopt) before
# the C++ one; either library provides what nlopt.hpp calls.
if(TARGET NLopt::nlopt_cxx)
  set(GRANULAR_GPR_NLOPT NLopt::nlopt_cxx)
else()
  set(GRANULAR_GPR_NLOPT NLopt::nlopt)
endif()
add_library(granular_gpr STATIC
  src/kernel.cpp
  src/mean_function.cpp
  src/training_data.cpp
  src/nlopt_seam.cpp
  src/likelihood.cpp
  src/blas_threads.cpp
  src/halton.cpp
  src/fit.cpp
  src/gp_model.cpp
  src/transfer.cpp
  src/inverse_solver.cpp
  src/mapped_inverse.cpp
  src/model_file.cpp
  src/csv.cpp
  src/cli.cpp)
add_library(granular::gpr ALIAS granular_gpr)
target_include_directories(granular_gpr PUBLIC include)
target_link_libraries(granular_gpr
  PUBLIC granular::common Eigen3::Eigen nlohmann_json::nlohmann_json ${GRANULAR_GPR_NLOPT}
  PRIVATE CLI11::CLI11 fmt::fmt ${CMAKE_DL_LIBS})
target_compile_features(granular_gpr PUBLIC cxx_std_20)
granular_warnings(granular_gpr)
# Dense linear algebra of the likelihood (Cholesky, inverse from the factor) through LAPACK
# where Debian provides it: liblapack.so.3 is the reference LAPACK, or OpenBLAS's when
# libopenblas0-pthread is installed (.ci/install-deps), the same library numpy/scipy use.
# Without it the same operations run in Eigen.
find_library(GRANULAR_GPR_LAPACK NAMES lapack liblapack.so.3)
if(GRANULAR_GPR_LAPACK)
  target_compile_definitions(granular_gpr PRIVATE GRANULAR_GPR_HAVE_LAPACK)
  target_link_libraries(granular_gpr PRIVATE ${GRANULAR_GPR_LAPACK})
endif()
# The batch prediction's triangular solve (one dtrsm for all points of a block) through
# Debian's libblas.so.3 where present: OpenBLAS's once libopenblas0-pthread is installed, with
# the CPU's widest vector units chosen at run time (the build targets baseline x86-64, so
# Eigen's own kernels use SSE2 only). Without it the solve runs in Eigen.
find_library(GRANULAR_GPR_BLAS NAMES blas libblas.so.3)
if(GRANULAR_GPR_BLAS)
  target_compile_definitions(granular_gpr PRIVATE GRANULAR_GPR_HAVE_BLAS)
  target_link_libraries(granular_gpr PRIVATE ${GRANULAR_GPR_BLAS})
endif()
# The batch prediction's exponentials through glibc's vector math library (libmvec, part of
# libc6): 4 doubles at a time on CPUs with AVX2 (chosen at run time), 2 otherwise; several
# times faster than one std::exp per entry, to within an ulp or two. x86-64 only; elsewhere
# or without it, std::exp.
find_library(GRANULAR_GPR_MVEC NAMES mvec libmvec.so.1)
if(GRANULAR_GPR_MVEC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_definitions(granular_gpr PRIVATE GRANULAR_GPR_HAVE_MVEC)
  target_link_libraries(granular_gpr PRIVATE ${GRANULAR_GPR_MVEC})
endif()
# Eigen's bounds assertions off inside this library (the presets keep NDEBUG undefined):
# they cost a branch per element access in the likelihood loops. Layout is unaffected.
target_compile_definitions(granular_gpr PRIVATE EIGEN_NO_DEBUG)
