#include "blas_threads.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <mutex>

namespace granular::gpr::detail {

void use_one_blas_thread() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (std::getenv("OPENBLAS_NUM_THREADS") != nullptr) return;
    // Looked up at run time: libblas.so.3 is OpenBLAS's or the reference one, by Debian's
    // alternatives, and only OpenBLAS has a thread pool.
    using SetThreads = void (*)(int);
    if (void* f = dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))
      reinterpret_cast<SetThreads>(f)(1);  // NOLINT(cppcoreguidelines-pro-type-reinterpret-cast)
  });
}

}  // namespace granular::gpr::detail
