# Warning sets, in one place.
#   granular_warnings(target)  strict warnings (host code)
#   granular_werror(target)    strict warnings as errors (shared/ and firmware/)
set(GRANULAR_STRICT_WARNINGS
    -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow
    -Wdouble-promotion -Wcast-align -Wformat=2)

function(granular_warnings target)
  target_compile_options(${target} PRIVATE ${GRANULAR_STRICT_WARNINGS})
endfunction()

function(granular_werror target)
  target_compile_options(${target} PRIVATE ${GRANULAR_STRICT_WARNINGS} -Werror)
endfunction()
